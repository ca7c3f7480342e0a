"""The one sleeve record reproduces the pile's own sleeve node set (issue 9: one geometry record)."""

from __future__ import annotations

import numpy as np
import pytest

from components.pile import Pile
from components.pile_model import PileGeometry, PileSpec, sleeve_node_indices
from structural.checks import SpecError
from structural.sleeve import SleeveGeometry

CASES = [  # penetration (m), dz (m), sleeve top above mudline (m), sleeve height (m)
    (40.0, 0.5, 3.0, 1.5),
    (50.5, 0.5, 3.0, 1.5),
    (40.2, 0.5, 3.0, 1.5),
    (40.0, 0.25, 3.0, 1.5),
    (43.3, 0.1, 3.0, 1.5),
    (40.0, 1.0, 3.0, 1.5),
    (30.0, 0.5, 2.2, 0.8),
]


@pytest.mark.parametrize("penetration, dz, top, height", CASES)
def test_record_gives_the_pile_node_set(penetration: float, dz: float, top: float, height: float) -> None:
    spec = PileSpec(geometry=PileGeometry(penetration=penetration, dz=dz), sleeve_height=height, sleeve_top_above_mudline=top)
    geo = spec.geometry
    rec = SleeveGeometry(height=height, top_above_mudline=top)
    ref = sleeve_node_indices(spec)
    np.testing.assert_array_equal(rec.node_indices(geo.z_nodes, geo.z_mudline, geo.dz), ref)
    np.testing.assert_array_equal(rec.pile_node_indices(geo.total_length, penetration, dz), ref)
    lay = rec.layout(geo.total_length, penetration, dz)
    np.testing.assert_array_equal(lay.indices, ref)
    # the pile component's port size comes from the same set
    pile = Pile(penetration=penetration, dz=dz, sleeve_height=height, sleeve_top_above_mudline=top)
    assert pile.ports["q_sleeve_x"].shape == (ref.size,)
    # reference point: mid-height, the sleeve top 'top' above the mudline
    assert lay.z_ref == pytest.approx(geo.z_mudline - top + height / 2, abs=1e-12)
    assert np.all(np.abs(lay.depths) <= height / 2 + 1e-9 * dz)


def test_thesis_case_has_four_nodes_half_a_metre_apart() -> None:
    lay = SleeveGeometry().layout(63.0, 40.0, 0.5)  # 8 m follower + 55 m pile
    np.testing.assert_allclose(lay.depths, [-0.75, -0.25, 0.25, 0.75], atol=1e-12)


def test_empty_sleeve_is_a_clear_error() -> None:
    with pytest.raises(SpecError, match="holds no pile node"):
        SleeveGeometry(height=0.3).pile_node_indices(63.0, 40.5, 1.0)
    with pytest.raises(SpecError, match="SleeveGeometry.height"):
        SleeveGeometry(height=-1.0)
