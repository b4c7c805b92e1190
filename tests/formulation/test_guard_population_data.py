"""The population data's refusals name what was given and what is valid."""
import pytest

from formulation.population_data import ROM_SD_SOURCES, rom_sd_deg


def test_an_unknown_sd_source_is_refused_naming_it_and_the_sources():
    assert ROM_SD_SOURCES == ("boone_azen", "roaas_andersson")  # the two published SDs (docs/ACCOMMODATION.md)
    with pytest.raises(ValueError, match=r"^rom sd source = 'soucie': expected one of boone_azen, roaas_andersson$"):
        rom_sd_deg("plantarflexion", "soucie")
