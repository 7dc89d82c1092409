"""One place per C twin holds its array layouts and tolerances: ``cdpr/<package>/layout.py``, read by the
plain-float code and the binding, and written into the ``layout.h`` the C reads. The committed headers
are what the layouts write, and the C sources hold no number of their own that the layouts hold."""
import re

import pytest

from cdpr.native import ROOT, kernel_sources
from cdpr.native.layout import header_path, header_text, layout, layout_modules, offsets, size
from cdpr.point_mass import layout as point_mass_layout
from cdpr.rigid_body import layout as rigid_body_layout
from cdpr.tension_distribution import layout as tension_distribution_layout

LAYOUTS = layout_modules()


def test_every_c_twin_has_its_layout():
    assert {m.__name__ for m in LAYOUTS} == {"cdpr.point_mass.layout", "cdpr.rigid_body.layout",
                                             "cdpr.tension_distribution.layout", "cdpr.trajectory_generation.layout"}
    assert {source.split("/")[0] for source in kernel_sources()} == {m.__name__.split(".")[1] for m in LAYOUTS}


@pytest.mark.parametrize("module", LAYOUTS, ids=lambda m: m.__name__)
def test_the_committed_header_is_what_its_layout_writes(module):
    assert header_path(module).read_text(encoding="utf-8") == header_text(module.HEADER), \
        f"{header_path(module)} is stale: run python -m cdpr.native.layout"


@pytest.mark.parametrize("source", kernel_sources())
def test_a_kernel_source_holds_no_tolerance_of_its_own(source):
    """Every small number a kernel compares with (``1e-9``, ``1e-18``) is a layout constant."""
    text = (ROOT / source).read_text(encoding="utf-8")
    assert re.findall(r"\b\d+(?:\.\d*)?e-?\d+\b", text) == []
    assert '#include "layout.h"' in (ROOT / source).with_suffix(".h").read_text(encoding="utf-8")


def test_the_tolerances_the_plain_float_code_and_the_c_share():
    text = {m.__name__: header_path(m).read_text(encoding="utf-8") for m in LAYOUTS}
    assert "#define CDPR_POINT_MASS_ON_ANCHOR 1e-09\n" in text["cdpr.point_mass.layout"]
    assert "#define CDPR_SPLIT_ON_PULLEY 1e-18\n" in text["cdpr.rigid_body.layout"]
    assert "#define CDPR_TENSION_DISTRIBUTION_TOLERANCE 1e-12\n" in text["cdpr.tension_distribution.layout"]
    assert "#define CDPR_TENSION_DISTRIBUTION_LOWER (-1)\n" in text["cdpr.tension_distribution.layout"]
    assert (point_mass_layout.ON_ANCHOR, rigid_body_layout.ON_PULLEY, tension_distribution_layout.DEGENERATE) == \
        (1e-9, 1e-18, 1e-12)


def test_offsets_count_every_field_before():
    fields = layout(("t", 1), ("state", {"": 6, "n": 2}), ("tau", "n"), ("carriages", (3, "n_c")), ("rest", None))
    assert offsets(fields, n=4, n_c=2) == {"t": 0, "state": 1, "tau": 15, "carriages": 19, "rest": 25}
    assert size(rigid_body_layout.PLANT, n=4) == 10 + 11 * 4
    assert size(point_mass_layout.TORQUE_INPUTS, n=5) == 14 + 2 * 5
    assert "#define CDPR_POINT_MASS_TORQUE_INPUTS_UPPER(n) (14 + (n))\n" in header_text(point_mass_layout.HEADER)
    assert "#define CDPR_SPLIT_CABLE_STATE_SIZE(n_c, n) (3 + (n_c) + 13 * (n))\n" in \
        header_text(rigid_body_layout.HEADER)
