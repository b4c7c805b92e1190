"""The pages and the JSON API of ``ankle-design serve``.

Pages: ``/`` the patient check, ``/cohort`` a cohort upload, ``/login`` the token's login.
API (every body JSON but the cohort's upload, every answer JSON but the downloads):

* ``GET /api/health`` -> ``{"status": "ok", "version": ...}``;
* ``POST /api/patient``: the options of ``ankle-design patients`` by their names with
  underscores (``height_m``, ``mass_kg``, ``sex``, ``plantar_deg``, ``dorsi_deg``,
  ``strength_fraction``, ``design``, ``redesign``, ``points``, ...), nothing assumed
  (:mod:`.patient_request`: the ankle limits measured, or ``ankle_limits: "not_measured"``
  with ``age_years``) -> the object ``ankle-design patients --json`` prints, with what the
  verdict rests on beyond the measurements (``ankle_limits``, ``body_size``) when it does;
  ``/api/patient/csv`` and ``/api/patient/pdf``: the same check as a CSV row and as a
  one-page PDF; ``/api/patient/cycle``: the linkage, the ankle angle and the torques over
  one crank turn (:mod:`.cycle`);
* ``POST /api/cohort-device``: a patient and a cohort device (``cohort_device``:
  ``common_mm`` and ``cranks_mm``, as ``cohort_device.json`` has them) -> each crank hole's
  check and the hole to use;
* ``POST /api/cohort``: multipart, field ``file``, a CSV file in the ``--cohort`` format,
  and optionally ``device`` (:mod:`.cohort_upload`) -> ``{"device": ..., "rows": [...],
  "summary": {...}}``, the rows of ``ankle-design patients --cohort FILE --json`` for that
  device; ``/api/cohort/csv``: the same rows as ``patients.csv`` with the device named.
"""
from __future__ import annotations

import functools
import logging

from flask import Blueprint, Response, current_app, jsonify, redirect, render_template, request

from formulation.patient import MOUNTINGS, SEXES
from studies.patients import ONE_PATIENT_KEYS, one_patient_request

from . import exports
from .auth import TOKEN_COOKIE, error_response, same_secret, token_digest
from .cohort_upload import MAX_LISTED_ROWS, cohort_patients
from .fields import LABELS, NORM_AGES, WEB_POINTS
from .inputs import InputError, cohort_device_values, from_refusal, json_object, patient_values
from .limits import MIN_TOKEN_CHARS
from .patient_request import refused_by_cli
from .workers import InvalidInput, TimeLimitExceeded, WorkerFailed

blueprint = Blueprint("web", __name__)
log = logging.getLogger("ankle_design.web")

#: an example cohort device for the form: the one `ankle-design reproduce` designs for the
#: NHANES 5th/50th/95th percentile women and men, settings 40, 55 and 72 deg, to 0.01 mm
EXAMPLE_COHORT_DEVICE = {"common_mm": {"ground": 284.74, "coupler": 300.0, "rocker": 155.89},
                         "cranks_mm": [50.0, 67.68, 86.44], "settings_deg": [40.0, 55.0, 72.0]}


def _settings():
    return current_app.extensions["ankle_design"]["settings"]


def compute(task: str, payload, field: str = "body"):
    """``task`` in a worker within the request's time limit: what every endpoint that computes
    calls (this blueprint's and the build and accommodation blueprints'). A refusal of the
    study code is a 422 naming the field it names, else ``field``."""
    settings, pool = _settings(), current_app.extensions["ankle_design"]["pool"]
    try:
        return pool.run(task, payload, settings.time_limit_s)
    except TimeLimitExceeded:
        raise InputError(504, "time_limit", f"the computation did not finish within this server's time limit of "
                         f"{settings.time_limit_s:g} s (serve --time-limit-s); a redesign on fewer crank angles "
                         "(NLP grid) is faster", field) from None
    except InvalidInput as exc:
        raise from_refusal(refused_by_cli(ValueError(str(exc)), field)) from None
    except WorkerFailed as exc:
        log.error("internal error in a worker on %s %s: %s", request.method, request.path, exc)
        raise RuntimeError("a worker failed") from None


@blueprint.app_errorhandler(InputError)
def refused(exc: InputError):
    """Bad input, on any blueprint's endpoint: JSON naming the field, with its status."""
    response = jsonify(exc.payload())
    response.status_code = exc.status
    return response


@functools.cache
def form_defaults() -> dict:
    """The defaults of the options that are not measurements of the patient, as
    ``ankle-design patients`` has them (the form shows them); no measurement is pre-filled."""
    request = one_patient_request({"height_m": 1.7, "mass_kg": 70.0, "sex": "male"})
    measured = ("height_m", "mass_kg", "sex", "plantar_deg", "dorsi_deg", "strength_fraction", "arm_torque_nm")
    return {k: list(v) if isinstance(v, tuple) else v
            for k, v in ((k, getattr(request, k)) for k in ONE_PATIENT_KEYS if k not in measured)}


def _download(body, mimetype: str, filename: str) -> Response:
    return Response(body, mimetype=mimetype, headers={"Content-Disposition": f'attachment; filename="{filename}"'})


# --- pages ---------------------------------------------------------------------------------------

@blueprint.get("/")
def patient_page():
    return render_template("patient.html", defaults=form_defaults(), sexes=SEXES, mountings=MOUNTINGS,
                           cohort_device=EXAMPLE_COHORT_DEVICE, settings=_settings(), labels=LABELS,
                           points=WEB_POINTS, norm_ages=NORM_AGES)


@blueprint.get("/cohort")
def cohort_page():
    return render_template("cohort.html", settings=_settings(), defaults=form_defaults(),
                           cohort_device=EXAMPLE_COHORT_DEVICE, labels=LABELS, max_listed=MAX_LISTED_ROWS)


@blueprint.route("/login", methods=["GET", "POST"])
def login():
    settings = _settings()
    if settings.token is None:
        return redirect("/", code=303)
    given = request.form.get("token") if request.method == "POST" else request.args.get("token")
    if given is None:
        return render_template("login.html", message=None, min_chars=MIN_TOKEN_CHARS)
    throttle = current_app.extensions["ankle_design"]["throttle"]
    wait = throttle.wait_s(request.remote_addr or "")
    if wait > 0:
        return render_template("login.html", message=f"Too many wrong tokens from this address: try again in "
                               f"{wait:.0f} s.", min_chars=MIN_TOKEN_CHARS), 429, {"Retry-After": str(int(wait) + 1)}
    if not same_secret(given, settings.token):
        throttle.failed(request.remote_addr or "")
        return render_template("login.html", message="That is not this server's token.",
                               min_chars=MIN_TOKEN_CHARS), 401
    response = redirect("/", code=303)  # the token leaves the address bar
    response.set_cookie(TOKEN_COOKIE, token_digest(settings.token), httponly=True, samesite="Strict", path="/")
    return response


# --- the API -------------------------------------------------------------------------------------

def _body() -> dict:
    return json_object(request.content_type, request.get_data(cache=False))


@blueprint.get("/api/health")
def health():
    from .exports import _version

    return jsonify({"status": "ok", "version": _version()})


def _with_basis(result: dict, basis: dict) -> dict:
    """The answer: the command line's object, then what the verdict rests on beyond the
    measurements (nothing when every measurement was entered)."""
    return {**result, **basis}


@blueprint.post("/api/patient")
def patient():
    req = patient_values(_body())
    return jsonify(_with_basis(compute("patient", req.values), req.basis))


@blueprint.post("/api/patient/cycle")
def patient_cycle():
    req = patient_values({**_body(), "redesign": False})
    return jsonify(compute("cycle", req.values))


@blueprint.post("/api/patient/csv")
def patient_csv():
    req = patient_values(_body())
    result = _with_basis(compute("patient", req.values), req.basis)
    return _download(exports.patient_csv(result), "text/csv", "patient-check.csv")


@blueprint.post("/api/patient/pdf")
def patient_pdf():
    req = patient_values(_body())
    pdf = compute("patient_pdf", {"values": req.values, "basis": req.basis})
    return _download(pdf, "application/pdf", "patient-check.pdf")


@blueprint.post("/api/cohort-device")
def cohort_device():
    payload, basis = cohort_device_values(_body())
    return jsonify(_with_basis(compute("cohort_device", payload, "cohort_device"), basis))


def _cohort() -> dict:
    patients, device = cohort_patients(request.files, request.form, _settings().max_cohort_rows)
    return compute("cohort", {"patients": patients, "device": device}, "device")


@blueprint.post("/api/cohort")
def cohort():
    return jsonify(_cohort())


@blueprint.post("/api/cohort/csv")
def cohort_csv():
    result = _cohort()
    return _download(exports.cohort_csv(result["rows"], result["device"]), "text/csv", "cohort-check.csv")


@blueprint.app_errorhandler(404)
def _not_found(exc):
    return error_response(404, "not_found", "no page or endpoint here; the pages are / and /cohort, the API "
                          "/api/patient, /api/cohort, /api/health")
