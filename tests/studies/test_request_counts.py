"""The whole-number bounds of the accommodation and build requests, on each side of each edge:
the optimiser's number of crank settings (1..5) and the build's settings count (1..6), each
refused naming the field, a bool or a float refused too."""
import pytest

from studies.accommodation.cli import MAX_OPTIMIZED_SETTINGS, AccommodationRequest
from studies.build import MAX_SETTINGS
from studies.build.cli import BuildRequest


@pytest.mark.parametrize("k, ok", [(0, False), (1, True), (MAX_OPTIMIZED_SETTINGS, True),
                                   (MAX_OPTIMIZED_SETTINGS + 1, False), (True, False), (2.0, False)])
def test_the_optimiser_takes_1_to_5_settings(k, ok):
    if ok:
        assert AccommodationRequest(optimize_settings=k).optimize_settings == k
    else:
        with pytest.raises(ValueError, match=rf"^optimize_settings = {k!r}: expected a whole number in "
                                             rf"1\.\.{MAX_OPTIMIZED_SETTINGS}$"):
            AccommodationRequest(optimize_settings=k)


@pytest.mark.parametrize("k, ok", [(0, False), (1, True), (MAX_SETTINGS, True), (MAX_SETTINGS + 1, False),
                                   (True, False), (3.0, False)])
def test_the_build_takes_1_to_6_settings_of_a_result_file(k, ok, tmp_path):
    source = str(tmp_path / "accommodation.json")  # only named here: the request does not read it
    if ok:
        assert BuildRequest(from_json=source, settings_count=k).settings_count == k
    else:
        with pytest.raises(ValueError, match=rf"^settings_count = {k!r}: expected a whole number in 1\.\.{MAX_SETTINGS}$"):
            BuildRequest(from_json=source, settings_count=k)
