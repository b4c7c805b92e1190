"""What a request gives, checked before any work: the JSON body of the patient endpoints,
the cohort device of a patient, the uploaded cohort file.

A body is read with bounds on nesting and on each number's length before any arithmetic
(:mod:`.bounded_json`); a patient's fields are checked in the clinic's words, nothing
assumed (:mod:`.patient_request`). A refusal is an :class:`InputError`: its status, the
field at fault (``field``, its page ``label`` and the ``value`` given) and, when several
fields are at fault, every one of them (``errors``), each message naming the field's label.
"""
from __future__ import annotations

import math

from studies.patients import one_patient_request
from studies.patients.request import MAX_SETTINGS

from . import bounded_json
from .bounded_json import json_safe
from .fields import FieldError, label
from .patient_request import PatientRequest, RequestRefused, read_patient, refused_by_cli

#: what a JSON value is, in JSON's words (never the interpreter's type names)
JSON_KINDS = (((bool,), "true or false"), ((type(None),), "null"), ((str,), "a string"), ((list,), "an array"),
              ((object,), "a number"))
COHORT_DEVICE = "cohort_device"
COHORT_FILE = "file"  # the cohort upload's file field (:mod:`.cohort_upload`)


class InputError(Exception):
    """A request the server refuses: HTTP ``status``, an ``error`` code, the ``message``, and
    the ``field`` (and its ``value``) when one field is at fault; ``errors``: every field at
    fault (FieldError), ``detail``: the command line's own line for it, when it has one."""

    def __init__(self, status: int, error: str, message: str, field: str | None = None, value=None,
                 errors=(), detail: str | None = None):
        super().__init__(message)
        self.status, self.error, self.message, self.field, self.value = status, error, message, field, value
        self.errors, self.detail = list(errors), detail

    def payload(self) -> dict:
        out = {"error": self.error, "message": self.message}
        if self.field is not None:
            out.update(field=self.field, label=label(self.field), value=json_safe(self.value))
        if self.errors:
            out["errors"] = [e.as_dict() for e in self.errors]
        if self.detail:
            out["detail"] = self.detail
        return out


def from_refusal(exc: RequestRefused) -> InputError:
    first = exc.errors[0]
    return InputError(422, "invalid_input", exc.message, first.field, first.value, exc.errors, exc.detail)


def json_object(content_type: str | None, data: bytes) -> dict:
    """The request's body as a JSON object: 415 when it is not sent as JSON, 400 when it is
    not strict JSON (NaN and Infinity included) or nests too deep, 422 when it is not an
    object. Every refusal names the field ``body``."""
    def malformed(status: int, code: str, message: str):
        return InputError(status, code, f"{label('body')}: {message}", "body", None)

    if (content_type or "").split(";")[0].strip().lower() != "application/json":
        raise malformed(415, "unsupported_media_type", "expected a JSON body with Content-Type: application/json")
    try:
        body = bounded_json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise malformed(400, "malformed_json", "the body is not UTF-8 text; expected a JSON object") from None
    except bounded_json.BodyTooDeep as exc:
        raise malformed(400, "malformed_json", f"{exc}; expected a JSON object of fields") from None
    except ValueError as exc:  # json.JSONDecodeError is one
        where = f" at line {exc.lineno}, column {exc.colno}" if hasattr(exc, "lineno") else ""
        what = exc.msg if hasattr(exc, "msg") else str(exc)
        raise malformed(400, "malformed_json", f"the body is not strict JSON ({what}{where}); expected a JSON "
                        "object") from None
    if not isinstance(body, dict):
        kind = next(name for types, name in JSON_KINDS if isinstance(body, types))
        raise InputError(422, "invalid_input", f"{label('body')}: {kind}; expected a JSON object of the fields",
                         "body", None)
    return body


def patient_values(body: dict, extra_keys=()) -> PatientRequest:
    """The body's patient, checked in the clinic's words and as ``ankle-design patients``
    checks it (:func:`.patient_request.read_patient`)."""
    try:
        return read_patient(body, extra_keys)
    except RequestRefused as exc:
        raise from_refusal(exc) from None


def _number_list(name: str, value, n_min: int, n_max: int, what: str) -> list:
    ok = (isinstance(value, list) and n_min <= len(value) <= n_max
          and all(not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) and v > 0
                  for v in value))
    if not ok:
        count = f"{n_min}" if n_min == n_max else f"{n_min} to {n_max}"
        raise InputError(422, "invalid_input", f"{label(COHORT_DEVICE)}: {name} = {json_safe(value, 60)!r}: "
                         f"expected {count} {what}, each a length above 0 mm", COHORT_DEVICE, value)
    return [float(v) for v in value]


def cohort_device_lengths(device) -> tuple[list, list]:
    """``([ground, coupler, rocker], cranks)`` in mm of a ``cohort_device`` object (the shape
    of cohort_device.json: ``common_mm`` {ground, coupler, rocker}, ``cranks_mm``, 1 to
    MAX_SETTINGS crank holes); InputError naming ``cohort_device`` otherwise."""
    if not isinstance(device, dict) or set(device) - {"common_mm", "cranks_mm", "settings_deg"} \
            or not {"common_mm", "cranks_mm"} <= set(device):
        raise InputError(422, "invalid_input", f"{label(COHORT_DEVICE)}: {json_safe(device, 60)!r}: expected the "
                         "common lengths (common_mm: ground, coupler, rocker) and the crank of each hole (cranks_mm), "
                         "the shape of cohort_device.json", COHORT_DEVICE, device)
    common = device["common_mm"]
    if not isinstance(common, dict) or set(common) != {"ground", "coupler", "rocker"}:
        raise InputError(422, "invalid_input", f"{label(COHORT_DEVICE)}: the common lengths "
                         f"{json_safe(common, 60)!r}: expected ground, coupler and rocker, mm", COHORT_DEVICE, common)
    common_mm = _number_list("the common lengths", [common["ground"], common["coupler"], common["rocker"]],
                             3, 3, "lengths (ground, coupler, rocker)")
    return common_mm, _number_list("the crank of each hole", device["cranks_mm"], 1, MAX_SETTINGS, "crank lengths")


def cohort_device_values(body: dict) -> tuple[dict, dict]:
    """A patient and a cohort device (``cohort_device``: ``common_mm`` {ground, coupler,
    rocker} and ``cranks_mm``, the shape of ``cohort_device.json``), each crank hole a device
    checked as ``ankle-design patients --design`` checks it: (the worker's payload, the
    answer's basis)."""
    for key in ("design", "redesign"):
        if key in body:
            raise InputError(422, "invalid_input", f"{label(key)}: not with a cohort device (its crank holes are the "
                             "devices checked)", key, body[key])
    common_mm, cranks = cohort_device_lengths(body.get(COHORT_DEVICE))
    request = patient_values(body, extra_keys=(COHORT_DEVICE,))
    ground, coupler, rocker = common_mm
    for crank in cranks:
        try:
            one_patient_request({**request.values, "design": [ground, crank, coupler, rocker]})
        except ValueError as exc:
            refusal = refused_by_cli(exc, COHORT_DEVICE)
            first = refusal.errors[0]
            if first.field == "design":
                refusal.errors = [FieldError(COHORT_DEVICE, first.message.replace(label("design"),
                                                                                  label(COHORT_DEVICE), 1),
                                             body[COHORT_DEVICE])]
            raise from_refusal(refusal) from None
    return {"values": request.values, "common_mm": common_mm, "cranks_mm": cranks}, request.basis
