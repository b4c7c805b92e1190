"""A patient request of the web app: nothing assumed, every field checked in the clinic's
words (:mod:`.fields`), and what the verdict rests on beyond what was entered.

* **Required**: the sex, height, body mass and strength fraction, and the ankle limits:
  both measured limits, or ``"ankle_limits": "not_measured"`` with the patient's
  ``age_years``. Then the limits are the published mean for the patient's sex and age band
  (Soucie et al. 2011, the data the accommodation study draws from:
  :func:`formulation.population_data.rom_mean_deg`) and the answer carries
  ``ankle_limits`` saying that the verdict rests on a population norm, not on this patient.
  Every missing field is named at once.
* **Plausible body size**: a height and mass whose BMI (mass / height^2) lies outside
  :data:`PLAUSIBLE_BMI` are refused, the BMI and the reason shown, unless the request
  confirms them (``confirm_body_size``); a confirmed one is checked and the answer says so
  (``body_size``). Sources of the bounds: docs/WEB.md.
* Then the fields make the request of ``ankle-design patients``
  (:func:`studies.patients.one_patient_request`), checked by it; a refusal only it makes is
  shown under the field's label, its own words kept as ``detail``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from formulation.population_data import AGE_BANDS, population_table, rom_mean_deg
from studies.patients import ONE_PATIENT_KEYS, one_patient_request

from .fields import FieldError, LABELS, check_field, label, shown

#: BMI, kg/m^2, inside which a height and mass are taken as entered (docs/WEB.md: the lowest
#: BMI of survival, Henry 1990; far above WHO's class III obesity, 40)
PLAUSIBLE_BMI = (12.0, 70.0)
WEB_KEYS = ("ankle_limits", "age_years", "confirm_body_size")
REQUIRED = ("sex", "height_m", "mass_kg", "strength_fraction")
LIMITS = ("plantar_deg", "dorsi_deg")
SEX_WORDS = {"female": "women", "male": "men"}


class RequestRefused(Exception):
    """The request's fields refused: one FieldError per field at fault, in the form's order."""

    def __init__(self, errors: list, detail: str | None = None):
        super().__init__(errors[0].message)
        self.errors, self.detail = errors, detail

    @property
    def message(self) -> str:
        missing = [e.field for e in self.errors if e.missing]
        others = [e.message for e in self.errors if not e.missing]
        limits = " (the ankle limits: enter both as measured, or mark them not measured)" \
            if set(LIMITS) & set(missing) else ""
        head = [f"Missing: {', '.join(label(f) for f in missing)}{limits}."] if missing else []
        return " ".join(head + others)


@dataclass(frozen=True)
class PatientRequest:
    """``values``: the options of ``ankle-design patients`` (measured or norm limits filled
    in); ``basis``: what the answer adds about what the verdict rests on (JSON)."""

    values: dict
    basis: dict = field(default_factory=dict)


def age_band(age_years: float) -> str:
    """The band of the ankle norms (``20-44``, ``45-69``) an age in years falls in."""
    whole = int(age_years)
    for band in AGE_BANDS:
        lo, hi = (int(x) for x in band.split("-"))
        if lo <= whole <= hi:
            return band
    raise ValueError(f"age {age_years!r}: no age band of the ankle norms")


def ankle_norm(sex: str, age_years: float) -> dict:
    """The published mean ankle limits for ``sex`` and the age band of ``age_years``, with
    the note every output shows."""
    band = age_band(age_years)
    plantar = rom_mean_deg("plantarflexion", sex, band)
    dorsi = rom_mean_deg("dorsiflexion", sex, band)
    source = population_table()[("plantarflexion_deg", sex, band, "mean")].source
    note = (f"Ankle limits not measured: this verdict rests on a population norm, not on this patient: the mean "
            f"of {SEX_WORDS[sex]} aged {band} ({plantar:g} deg plantarflexion, {dorsi:g} deg dorsiflexion; "
            "Soucie et al. 2011). Measure the patient's ankle before relying on the range verdict.")
    return {"source": "population_norm", "sex": sex, "age_band": band, "plantar_deg": plantar,
            "dorsi_deg": dorsi, "reference": source, "note": note}


def bmi(height_m: float, mass_kg: float) -> float:
    return mass_kg / height_m ** 2


def body_size_doubt(height_m: float, mass_kg: float) -> str | None:
    """Why a height and mass are implausible together (their BMI outside PLAUSIBLE_BMI), or None."""
    b, (lo, hi) = bmi(height_m, mass_kg), PLAUSIBLE_BMI
    if lo <= b <= hi:
        return None
    side = "below the lowest BMI a person survives" if b < lo else "far above the heaviest class of obesity"
    return (f"{height_m:g} m and {mass_kg:g} kg give a BMI of {b:.1f} kg/m2, {side} (plausible: {lo:g} to "
            f"{hi:g}); check both values, or confirm them if they are right.")


def _missing(name: str) -> FieldError:
    fix = "; enter the measured limit, or mark the ankle limits not measured" if name in LIMITS else ""
    return FieldError(name, f"{label(name)}: missing{fix}.", missing=True)


def _checked(body: dict, allowed) -> tuple[dict, list]:
    """Each field given, checked; the FieldErrors of unknown, missing and bad fields."""
    errors, checked = [], {}
    for key in body:
        if key not in allowed:
            errors.append(FieldError(key, f"{shown(key)}: not a field of this request; the fields are "
                                          f"{', '.join(allowed)}.", body[key]))
    measured = body.get("ankle_limits", "measured") != "not_measured"
    needed = REQUIRED + (LIMITS if measured else ("age_years",))
    for key in [k for k in LABELS if k in allowed] + [k for k in allowed if k not in LABELS]:
        if key not in body:
            if key in needed:
                errors.append(_missing(key))
            continue
        try:
            checked[key] = check_field(key, body[key])
        except FieldError as exc:
            errors.append(exc)
    if not measured:
        errors += [FieldError(k, f"{label(k)}: given, but the ankle limits are marked not measured; enter both "
                                 "limits as measured, or leave them empty.", body[k]) for k in LIMITS if k in body]
    return checked, errors


def read_patient(body: dict, extra_keys=()) -> PatientRequest:
    """The checked patient request of ``body`` (RequestRefused naming every field at fault);
    ``extra_keys`` are the endpoint's own fields, checked by the endpoint."""
    allowed = tuple(k for k in ONE_PATIENT_KEYS + WEB_KEYS + tuple(extra_keys))
    checked, errors = _checked({k: v for k, v in body.items() if k not in extra_keys},
                               [k for k in allowed if k not in extra_keys])
    if "plantar_deg" in checked and "dorsi_deg" in checked and checked["plantar_deg"] + checked["dorsi_deg"] >= 180:
        errors.append(FieldError("plantar_deg", f"{label('plantar_deg')} and {label('dorsi_deg')}: together "
                                 f"{checked['plantar_deg'] + checked['dorsi_deg']:g} deg; the ankle's whole range "
                                 "must be under 180 deg.", body["plantar_deg"]))
    basis = {}
    if "height_m" in checked and "mass_kg" in checked:
        doubt = body_size_doubt(checked["height_m"], checked["mass_kg"])
        if doubt and not checked.get("confirm_body_size"):
            errors.append(FieldError("mass_kg", f"{label('height_m')} and {label('mass_kg')}: {doubt}",
                                     body["mass_kg"], confirm="confirm_body_size"))
        elif doubt:
            basis["body_size"] = {"bmi": round(bmi(checked["height_m"], checked["mass_kg"]), 1),
                                  "plausible_bmi": list(PLAUSIBLE_BMI),
                                  "note": f"Height and mass confirmed as entered: {doubt.split(';')[0]}."}
    if errors:
        raise RequestRefused(errors)
    values = {k: body[k] for k in ONE_PATIENT_KEYS if k in body}
    if checked.get("ankle_limits") == "not_measured":
        norm = ankle_norm(checked["sex"], checked["age_years"])
        values.update(plantar_deg=norm["plantar_deg"], dorsi_deg=norm["dorsi_deg"])
        basis["ankle_limits"] = norm
    try:
        one_patient_request(values)
    except ValueError as exc:
        refusal = refused_by_cli(exc)
        refusal.errors[0].value = body.get(refusal.errors[0].field)
        raise refusal from None
    return PatientRequest(values, basis)


_LEAD = re.compile(r"(?:--)?([a-z][a-z0-9_-]*)(?: = [^:]*?)?\s*:\s*")
_OPTION = re.compile(r"--([a-z][a-z0-9-]*)")
_CLASS_FIELD = re.compile(r"\b[A-Z][A-Za-z]+\.[a-z_]+(?: \+ [a-z_]+)? = ")


def plain_words(text: str) -> str:
    """A command-line message without its option and class names: ``--redesign`` becomes the
    page's label, ``Patient.mass_kg = 9999.0: ...`` reads ``9999.0: ...``."""
    text = _OPTION.sub(lambda t: f"'{label(t.group(1).replace('-', '_'))}'", text)
    return _CLASS_FIELD.sub("", text)


def clinic_text(message: str, default_field: str = "body") -> tuple[str, str]:
    """``(field, message)`` of a command-line refusal: the field it names (else
    ``default_field``), and the message under that field's label, the option names turned
    into the page's labels."""
    message = " ".join(message.split())
    m = _LEAD.match(message)
    name = m.group(1).replace("-", "_") if m else None
    if name in LABELS:
        rest = message[m.end():]
    else:
        name, rest = default_field, message
    rest = plain_words(rest)
    return name, f"{label(name)}: {rest[:1].upper()}{rest[1:]}".rstrip(".") + "."


def refused_by_cli(exc: ValueError, default_field: str = "body") -> RequestRefused:
    """The RequestRefused of a ValueError the study code raised (its line kept as ``detail``)."""
    detail = " ".join(str(exc).split())
    name, message = clinic_text(detail, default_field)
    return RequestRefused([FieldError(name, message)], detail)
