"""A load-case job's setup read back from what is stored of it."""

from __future__ import annotations

from service.load_case_fits import CaseSource, job_from_setup, setup_of
from service.load_case_upload import job_from_form


def test_a_stored_setup_gives_back_the_job_it_was_made_from() -> None:
    files = [("tare.csv", b"t"), ("laden.csv", b"l")]
    table = "file,mass,gauge_pressure_pa,label\ntare.csv,6000,2.5e5,tare\nladen.csv,9600,4e5,\n"
    assignments = {
        "fixed": ["rubber_damping_n_s_per_m=2000"],
        "bounds": ["area_slope_m=0.001:1"],
        "sharing": ["orifice_damping_n_s_per_m=proportional_to_pressure"],
    }
    job = job_from_form(files, table, ambient_pressure_pa=95000.0, assignments=assignments,
                        options='{"intervals": "wald", "seed": 3}', max_points=1000)  # fmt: skip
    again = job_from_setup(list(job.cases), setup_of(job), 1000)
    assert again == job
    assert setup_of(job)["bounds"] == {"area_slope_m": [0.001, 1.0]}
    assert [c.where for c in job.cases] == ["tare.csv", "laden.csv"]
    assert isinstance(job.cases[0], CaseSource) and job.cases[1].label == ""
