"""The computations of the web app, run in its worker processes (:mod:`.workers`).

Each task takes a JSON-ready payload and the worker's own cache (the redesign's solvers) and
returns JSON-ready data (the PDF: bytes). The patient tasks go through
:func:`studies.patients.one_patient_request` (the :class:`studies.patients.PatientsRequest`
``ankle-design patients`` builds from its options) and :func:`studies.patients.one_patient`,
the function it runs, so ``patient`` returns the very object that
``ankle-design patients --json`` prints for the same options; a bad value raises the
ValueError whose message the command line prints.
"""
from __future__ import annotations

from formulation.patient import design_for
from studies.patients import one_patient, one_patient_request
from studies import engine
from studies.patients.cohort import CohortStudyConfig, Counts, block_rows
from studies.patients.device import setting_to_use
from studies.patients.rows import public_json

from .population_share import accommodation_task
from .cycle import cycle_view


def patient(values: dict, cache: dict) -> dict:
    """The object of ``ankle-design patients --json`` for the options ``values``."""
    return public_json(one_patient(one_patient_request(values)))


def cycle(values: dict, cache: dict) -> dict:
    """:func:`.cycle.cycle_view` of the device of ``values`` under that patient's load."""
    request = one_patient_request({**values, "redesign": False})
    person = request.patient
    return cycle_view(person, design_for(person, request.device, request.model), request.mounting)


def cohort_device(payload: dict, cache: dict) -> dict:
    """A cohort device's crank holes checked for one patient: per hole the object of
    ``ankle-design patients --design GROUND CRANK COUPLER ROCKER --json``, and which hole to
    use (:func:`studies.patients.device.setting_to_use`). ``payload``: ``values`` (the
    patient's options, no ``design``), ``common_mm`` (ground, coupler, rocker) and
    ``cranks_mm``."""
    ground, coupler, rocker = payload["common_mm"]
    checks = [patient({**payload["values"], "design": [ground, crank, coupler, rocker]}, cache)
              for crank in payload["cranks_mm"]]
    use = setting_to_use([(c["device_swing_deg"], c["verdict"]) for c in checks])
    return {"common_mm": {"ground": ground, "coupler": coupler, "rocker": rocker},
            "cranks_mm": list(payload["cranks_mm"]), "settings": checks, "use": use}


def _cohort_rows(patients: tuple, lengths_mm, cache: dict) -> list:
    """The rows of ``ankle-design patients --cohort FILE --design LENGTHS --json``."""
    config = CohortStudyConfig(patients=tuple(patients), design_mm=tuple(lengths_mm),
                               block_size=max(len(patients), 1))
    return [public_json(row) for block, result in engine.solve_here("studies.patients.cohort", config)
            for row in block_rows(block, result, config)]


def cohort(payload: dict, cache: dict) -> dict:
    """The rows of ``ankle-design patients --cohort FILE --json`` for ``payload["patients"]``
    (``(id, Patient)`` pairs, the default options) on ``payload["device"]``
    (:func:`.cohort_upload.read_device`), and how many pass each verdict
    (:class:`studies.patients.cohort.Counts`). On a cohort device each patient is checked on
    every crank hole and the row is that of the hole to use
    (:func:`studies.patients.device.setting_to_use`; none suits: the first), ``crank_hole``
    naming it (1, 2, ...; None: none suits)."""
    device, patients = payload["device"], payload["patients"]
    per_hole = [_cohort_rows(patients, lengths, cache) for lengths in device["settings_mm"]]
    rows, counts = [], Counts()
    for i in range(len(patients)):
        checks = [hole[i] for hole in per_hole]
        if device["kind"] == "cohort":
            use = setting_to_use([(c["device_swing_deg"], c["verdict"]) for c in checks])
            row = {**checks[use or 0], "crank_hole": None if use is None else use + 1}
        else:
            row = checks[0]
        rows.append(row)
        counts.add(row)
    return {"device": {"kind": device["kind"], "name": device["name"], "settings_mm": device["settings_mm"]},
            "rows": rows, "summary": counts.as_dict()}


def patient_pdf(payload: dict, cache: dict) -> bytes:
    """The one-page PDF of the patient check for ``payload["values"]`` (:func:`.exports.patient_pdf`):
    the result, what it rests on (``payload["basis"]``), and the checked device drawn over its cycle."""
    from .exports import patient_pdf as render

    values = payload["values"]
    return render(values, {**patient(values, cache), **payload["basis"]}, cycle(values, cache))


def build_pack(payload: dict, cache: dict) -> bytes:
    """The zip of the 2D build pack (``POST /api/build``) of the device the page shows: the
    lengths in ``payload["values"]["design"]`` (the paper's without), or a cohort device's
    common lengths and crank holes; under that patient's load (the check's F_E and r_E),
    made in memory (:func:`studies.build.outputs.pack_zip`)."""
    from studies.build import BuildConfig, build
    from studies.build.outputs import pack_files, pack_zip

    values = payload["values"]
    if "cranks_mm" in payload:
        ground, coupler, rocker = payload["common_mm"]
        cranks = tuple(payload["cranks_mm"])
        result = patient({**values, "design": [ground, cranks[0], coupler, rocker]}, cache)
        source = "the cohort device shown on the patient page"
    else:
        result = patient(values, cache)
        ground, crank, coupler, rocker = result["lengths_mm"]
        cranks = (crank,)
        source = "the device shown on the patient page"
    config = BuildConfig(ground_mm=ground, crank_mm=cranks, coupler_mm=coupler, rocker_mm=rocker,
                         load_n=result["load_n"], load_arm_mm=result["load_arm_mm"], source=source)
    files, _ = pack_files(build(config), cad=False)
    return pack_zip(files, folder="device-build-pack")


TASKS = {"patient": patient, "cycle": cycle, "cohort_device": cohort_device, "cohort": cohort,
         "patient_pdf": patient_pdf, "build_pack": build_pack, "accommodation": accommodation_task}
