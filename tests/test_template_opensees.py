"""The shipped template against an independent FEM: OpenSees built from the same data file.

OpenSees (openseespy, a test extra) meshes the file itself with ElasticTimoshenkoBeam
elements, rigidLink beam constraints for the offsets, the same rigid-body masses and pinned
jack bases (see tests/opensees_helpers.py for the two modelling differences it bridges).
Issue 8 asks for 0.1 % on statics and 0.5 % on the first 10 frequencies (asserted here);
with the same element theory on both sides the measured differences are at round-off
(about 2e-13 of the largest displacement and 4e-11 in frequency).
"""

from __future__ import annotations

import numpy as np
import pytest

from structural.template_model import TemplateModel, load_template

try:
    from opensees_helpers import build_template, node_results, opensees
except ImportError:  # pragma: no cover - run from the repository root, tests/ on sys.path
    from tests.opensees_helpers import build_template, node_results, opensees

try:
    OPS = opensees()
except ImportError:  # the only reason to skip: openseespy is not installed
    OPS = None

pytestmark = pytest.mark.skipif(OPS is None, reason="openseespy is not installed (test extra)")

SLEEVE_LOAD = (2.0e5, 1.0e5, 0.0, 0.0, 0.0, 0.0)  # N, N m: a horizontal load on SP2


@pytest.fixture(scope="module")
def compared():
    spec = load_template()
    tags = build_template(OPS, spec, sleeve="SP2", sleeve_load=SLEEVE_LOAD)
    disp, freqs = node_results(OPS, spec, tags, n_modes=10)
    OPS.wipe()
    ours = TemplateModel(spec, sleeves=("SP2",), reduction="none", rayleigh_love=False)
    u = ours.static_full(np.array([SLEEVE_LOAD]))
    mine = {n: u[6 * ours.tm.node_index[n] + np.arange(6)] for n in spec.nodes}
    return spec, disp, freqs, mine, ours.natural_frequencies(10)


def test_static_displacements_and_rotations_of_every_node_agree(compared) -> None:
    spec, disp, _, mine, _ = compared
    O = np.array([disp[n] for n in spec.nodes])
    U = np.array([mine[n] for n in spec.nodes])
    for part in (slice(0, 3), slice(3, 6)):  # translations, rotations
        scale = np.abs(O[:, part]).max()
        assert scale > 0
        assert np.abs(U[:, part] - O[:, part]).max() <= 1e-3 * scale
    # not a trivial agreement: the sleeve load and the self-weight both deform the frame
    assert np.abs(O[:, 2]).max() > 1e-4 and np.abs(O[:, 0]).max() > 1e-4


def test_first_ten_natural_frequencies_agree(compared) -> None:
    _, _, freqs, _, mine = compared
    assert len(freqs) == 10 and freqs[0] > 1.0
    np.testing.assert_allclose(mine, freqs, rtol=5e-3)
