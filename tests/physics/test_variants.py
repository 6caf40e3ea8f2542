"""Adding a variant is one file and one registry line (config/variants.py): a test-only
density diffusion, its term in tests/physics/doubled_molteni.py and one ``register`` call,
is accepted by the config, named in the plan and compiled into the step."""
import numpy as np
import pytest

from taichi_sph.config import ConfigError, load_config, variants
from taichi_sph.config.variants import DENSITY_DIFFUSION, Variant
from taichi_sph.driver import describe, run_case
from taichi_sph.validation.cases import read_csv

pytestmark = pytest.mark.physics
TINY = ["numerics.dx=0.05", "run.end_time=0.3", "run.output_interval=0.1",
        "run.cpu_threads=1"]


@pytest.fixture
def doubled(monkeypatch):
    """The variant registered for the test only (the registry as it was afterwards)."""
    monkeypatch.setitem(variants._REGISTRY, DENSITY_DIFFUSION,
                        dict(variants._REGISTRY[DENSITY_DIFFUSION]))
    return variants.register(Variant(DENSITY_DIFFUSION, "doubled_molteni2009",
                                     "twice Molteni & Colagrossi's term (a test)", "",
                                     "doubled_molteni"))


def test_an_unregistered_name_is_refused_naming_the_registered_ones():
    with pytest.raises(ConfigError, match="one of 'none', 'molteni2009', 'fourtakas2019'"):
        load_config("configs/dam_break.toml", ['numerics.density_diffusion="doubled"'])


def test_a_name_registered_twice_is_an_error():
    with pytest.raises(ValueError, match="registered already"):
        variants.register(Variant(DENSITY_DIFFUSION, "molteni2009", "again", ""))


def test_a_registered_variant_runs_as_its_term_says(doubled, tmp_path):
    """With δ/2 the doubled term is molteni2009 with δ: the same probes and energies, to
    the round-off of multiplying by 2 and by δ/2 in a different order."""
    cfg = load_config("configs/dam_break.toml",
                      TINY + ['numerics.density_diffusion="doubled_molteni2009"',
                              "numerics.delta=0.05"])
    info, _, _ = describe(cfg)
    assert any("doubled_molteni2009" in p for p in info["passes"])
    run_case(cfg, tmp_path / "doubled", progress=False)
    run_case(load_config("configs/dam_break.toml",
                         TINY + ['numerics.density_diffusion="molteni2009"']),
             tmp_path / "molteni", progress=False)
    a, b = (read_csv(tmp_path / k / "series.csv") for k in ("doubled", "molteni"))
    for column in ("kinetic_J", "potential_J", "internal_J", "front_x_m"):
        other = np.interp(a["time_s"], b["time_s"], b[column])
        scale = np.ptp(b[column])
        assert np.max(np.abs(a[column] - other)) <= 1e-3 * scale, column
    none = tmp_path / "none"
    run_case(load_config("configs/dam_break.toml",
                         TINY + ['numerics.density_diffusion="none"']), none, progress=False)
    c = read_csv(none / "series.csv")         # and the term does something
    other = np.interp(c["time_s"], b["time_s"], b["internal_J"])
    assert np.max(np.abs(c["internal_J"] - other)) > 1e-2 * np.ptp(b["internal_J"])
