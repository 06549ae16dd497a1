"""The redesigns keep every number: the digests of bags, reports, a sweep table and the core's paths as stored.

The digests in test/data/fingerprints.json were made by the code before a change of structure;
test/fingerprint.py says what each covers and how to write them again after an intended change of
the numbers.
"""

from __future__ import annotations

import json

import pytest

from test.fingerprint import JOBS, STORE, fingerprints


@pytest.mark.slow
@pytest.mark.parametrize('job', list(JOBS))
def test_numbers_are_as_stored(job: str) -> None:
    """Every digest of the job equals the stored one (a differing key names the output that changed)."""
    want = json.loads(STORE.read_text())
    got = fingerprints([job])
    assert got, job
    differ = sorted(k for k in got if want.get(k) != got[k])
    assert differ == [], f'outputs whose bytes changed: {differ}'
