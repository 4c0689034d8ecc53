"""Top tension in newtons (``riser.top_tension``, ``drillstring.top_tension``) as an
alternative to the ratios: one or the other, the same structure either way, live too."""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.case import Case, ConfigError, case_from_dict, case_to_dict, with_overrides
from drillriser_ros.engine import Twin
from drillriser_ros.engine.assembly import assemble
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors import params as prm

COARSE = {"water_depth": 500.0, "mesh.element_length": 25.0}


def _case(**over) -> Case:
    return load_case(overrides={**COARSE, **over})


def test_newtons_give_the_same_structure_as_the_ratio():
    """riser.top_tension = 1.3 W and drillstring.top_tension = 1.1 W_ds build the same
    stiffness as the ratios 1.3 / 1.1 (to round-off: the same numbers, another path)."""
    ratio = _case(**{"riser.top_tension_ratio": 1.3, "drillstring.top_tension_ratio": 1.1,
                     "drillstring.weight_on_bit": 2e3})
    s_ratio = assemble(ratio)
    w_r = s_ratio.riser_tension.submerged_weight_total
    w_d = s_ratio.drillstring_tension.submerged_weight_total
    newtons = with_overrides(ratio, {"riser.top_tension": 1.3 * w_r,
                                     "drillstring.top_tension": 1.1 * w_d})
    assert newtons.riser.top_tension == pytest.approx(1.3 * w_r)
    s_n = assemble(newtons)
    assert s_n.riser_tension.top_tension == pytest.approx(1.3 * w_r, rel=1e-14)
    # hook load off bottom minus weight on bit
    assert s_n.drillstring_tension.top_tension == pytest.approx(1.1 * w_d - 2e3, rel=1e-14)
    assert s_n.drillstring_tension.top_tension_ratio == pytest.approx(1.1, rel=1e-14)
    assert s_n.riser_tension.top_tension_ratio == pytest.approx(1.3, rel=1e-14)
    diff = abs(s_n.stiffness - s_ratio.stiffness).max()
    assert diff <= 1e-12 * abs(s_ratio.stiffness).max()


def test_both_forms_in_one_mapping_are_refused_naming_both_keys():
    for pipe in ("riser", "drillstring"):
        data = case_to_dict(Case())
        data[pipe]["top_tension"] = 2.0e6
        data[pipe]["top_tension_ratio"] = 1.3
        with pytest.raises(ConfigError) as err:
            case_from_dict(data)
        assert f"{pipe}.top_tension = " in str(err.value)
        assert f"{pipe}.top_tension_ratio = " in str(err.value)
    with pytest.raises(ConfigError, match="riser.top_tension_ratio"):
        with_overrides(Case(), {"riser.top_tension": 2e6, "riser.top_tension_ratio": 1.3})
    # 0 newtons means "use the ratio": no conflict
    data = case_to_dict(Case())
    data["riser"]["top_tension"] = 0.0
    assert case_from_dict(data).riser.top_tension_ratio == 1.2


def test_an_override_of_one_form_replaces_the_other():
    """--set riser.top_tension on a case file with a ratio (and back) is not a conflict."""
    c = load_case(overrides={"riser.top_tension": 2.5e6})
    assert c.riser.top_tension == 2.5e6
    assert "top_tension_ratio" not in case_to_dict(c)["riser"]
    back = with_overrides(c, {"riser.top_tension_ratio": 1.4})
    assert back.riser.top_tension == 0.0 and back.riser.top_tension_ratio == 1.4
    # the round trip of a case in newtons is the same case
    assert case_from_dict(case_to_dict(c)) == c


def test_set_operating_in_newtons_equals_the_ratio():
    """Twin.set_operating(riser_top_tension=N) gives the structure of the equivalent ratio;
    both forms of one string at once are refused."""
    case = _case()
    a, b = Twin(case), Twin(case)
    w = a.structure.riser_tension.submerged_weight_total
    a.set_operating(riser_top_tension_ratio=1.5)
    b.set_operating(riser_top_tension=1.5 * w)
    assert b.riser_top_tension == pytest.approx(a.riser_top_tension, rel=1e-14)
    assert b.riser_top_tension_ratio == pytest.approx(1.5, rel=1e-14)
    np.testing.assert_allclose(b.structure.stiffness.toarray(), a.structure.stiffness.toarray(),
                               rtol=0, atol=1e-12 * abs(a.structure.stiffness).max())
    wd = a.structure.drillstring_tension.submerged_weight_total
    b.set_operating(drillstring_top_tension=1.2 * wd, weight_on_bit=1e3)
    assert b.drillstring_top_tension == pytest.approx(1.2 * wd - 1e3, rel=1e-14)
    assert b.drillstring_top_tension_ratio == pytest.approx(1.2, rel=1e-14)
    # the ratio given later wins again
    b.set_operating(riser_top_tension_ratio=1.2)
    assert b.riser_top_tension == pytest.approx(1.2 * w, rel=1e-14)
    with pytest.raises(ValueError, match="riser_top_tension_ratio or riser_top_tension"):
        b.set_operating(riser_top_tension_ratio=1.3, riser_top_tension=2e6)


def test_node_operating_parameters_use_newtons_instead_of_the_ratio():
    """operating.<pipe>_top_tension > 0 is passed as newtons, 0 falls back to the ratio."""
    p = {**prm.operating_defaults(Case())}
    assert prm.operating_request(p) == {"weight_on_bit": 0.0, "riser_top_tension_ratio": 1.2,
                                        "drillstring_top_tension_ratio": 1.0}
    p["operating.riser_top_tension"] = 2.2e6
    req = prm.operating_request(p)
    assert req["riser_top_tension"] == 2.2e6 and "riser_top_tension_ratio" not in req
    c = with_overrides(Case(), {"riser.top_tension": 2.0e6})
    assert prm.operating_defaults(c)["operating.riser_top_tension"] == 2.0e6
    assert prm.operating_request(prm.operating_defaults(c))["riser_top_tension"] == 2.0e6


def test_summaries_report_both_forms():
    """summary.json's tensions give the newtons and the ratios (and the hook load)."""
    from drillriser_ros.commands.common import summary_base

    case = _case(**{"riser.top_tension": 2.0e6, "drillstring.weight_on_bit": 1e3})
    twin = Twin(case)
    t = summary_base("static", case, twin)["tensions"]
    w = twin.structure.riser_tension.submerged_weight_total
    assert t["riser_top_effective_tension_N"] == pytest.approx(2.0e6)
    assert t["riser_top_tension_ratio"] == pytest.approx(2.0e6 / w, rel=1e-14)
    wd = twin.structure.drillstring_tension.submerged_weight_total
    assert t["drillstring_hook_load_N"] == pytest.approx(1.0 * wd, rel=1e-14)
    assert t["drillstring_top_effective_tension_N"] == pytest.approx(wd - 1e3, rel=1e-14)
    assert t["drillstring_top_tension_ratio"] == pytest.approx(1.0, rel=1e-14)
