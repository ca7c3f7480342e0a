"""The single-blow scenario (thesis 4.3, Table 4.4): events, spectrum, energy, monolithic twin."""

import warnings

import numpy as np
import pytest
from scipy.signal import find_peaks

from cosim import Result
from cosim.cli import main
from scenarios import single_blow
from tests.energy_parts import away_from_hammer_events
from scenarios.single_blow import BAND_HZ, SCENARIO, energy_balance, first_blow_spectrum


def run(monolithic: bool) -> Result:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the sleeve inputs are free here (no template yet)
        system = SCENARIO.make(monolithic=monolithic)
        return system.run(SCENARIO.stop_time, SCENARIO.step, record=["mono.*"] if monolithic else SCENARIO.record)


@pytest.fixture(scope="module")
def cosim_run() -> Result:
    return run(monolithic=False)


def test_ram_leaves_the_anvil_at_about_3_ms(cosim_run):
    ev = single_blow.events(cosim_run)
    # thesis 4.3: "the ram detaches from the anvil after t = 3 ms"; this model: 2.69 ms
    assert 2.5e-3 <= ev["t_ram_leaves_anvil"] <= 3.5e-3
    # the shear stops with the first blow, when the anvil-follower contact opens after it
    assert ev["t_ram_leaves_anvil"] < ev["t_first_blow_end"] < 3.5e-3


def test_casing_leaves_at_once_and_lands_again_after_the_blow(cosim_run):
    ev = single_blow.events(cosim_run)
    # the casing rests on the anvil at t = 0; the blow drives the anvil away from it within
    # a few steps, and it lands again only after the ram has left (here 17.4 ms; the
    # thesis reports 5 ms with a different initial state, see the closing notes)
    assert ev["t_casing_leaves_anvil"] < 1e-4
    assert ev["t_ram_leaves_anvil"] < ev["t_casing_meets_anvil"] < SCENARIO.stop_time


def test_first_blow_spectrum_beyond_its_main_lobe_lies_in_700_to_3000_hz(cosim_run):
    share = single_blow.band_share(cosim_run)
    assert share > 0.7, share
    f, amp, duration = first_blow_spectrum(cosim_run)
    beyond = f > 1.5 / duration
    peaks, props = find_peaks(amp * beyond, prominence=0.02 * amp.max())
    strongest = peaks[np.argsort(props["prominences"])[::-1][:2]]
    assert np.all((f[strongest] >= BAND_HZ[0]) & (f[strongest] <= BAND_HZ[1])), f[strongest]


def test_energy_closes(cosim_run):
    r = cosim_run
    e0 = r["hammer.E_ram_kin"][0]
    assert e0 == pytest.approx(24e3, rel=1e-12)  # eq. 3.25 with Table 4.4's 24 kJ
    balance = energy_balance(r)
    # hammer and pile book the work of F_head by the same centred rule on the same values:
    # the interface cancels at every point, and the hammer's staggered discrete energy
    # telescopes; what is left is the second-order residue of the contact events
    # (3.1e-5 of the blow at h = 10 us, docs/physics.md)
    assert np.max(np.abs(balance - balance[0])) / e0 < 1e-4
    assert np.max(np.abs(r["hammer.W_follower"] - r["pile.W_F_head"])) <= 1e-12 * e0
    # away from the steps where a hammer spring opens or closes the balance is constant to
    # round-off (measured 4e-13 of the blow per step)
    away, events = away_from_hammer_events(r)
    assert 0 < events < 100
    assert np.max(np.abs(np.diff(balance)[away])) < 1e-11 * e0
    assert 0.8 * e0 < r["hammer.W_follower"][-1] < e0  # most of the blow enters the pile
    assert r["pile.W_damp_axial"][-1] > 0.8 * r["hammer.W_follower"][-1]  # radiated into the soil


def test_monolithic_twin_reproduces_the_cosimulation(cosim_run):
    mono = run(monolithic=True)
    compared = 0
    for name, values in cosim_run.items():
        twin = mono[f"mono.{name}"]
        if values.dtype == bool:
            np.testing.assert_array_equal(twin, values, err_msg=name)
            continue
        scale = np.max(np.abs(values))
        if scale == 0:
            assert np.all(twin == 0)
            continue
        assert np.max(np.abs(twin - values)) <= 1e-10 * scale, name
        compared += 1
    assert compared > 30


def test_cosim_run_single_blow_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "blow.npz"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "single_blow", "--stop", "0.004", "-o", str(out)]) == 0
    r = Result.load(out)
    assert r.metadata["system"] == "single_blow" and r.metadata["step"] == SCENARIO.step
    assert "t_ram_leaves_anvil" in capsys.readouterr().out
    for name in ("single_blow_force.png", "single_blow_hammer.png", "single_blow_strain_energy.png"):
        assert (tmp_path / name).stat().st_size > 20_000
    assert r.units["hammer.F_head"] == "N" and r.units["pile.e_strain_axial"] == "J/m"
