"""The named presets: the shipped frog ("paper") and the first model
("paper-v1"; docs/model.md)."""

import json

import pytest

from frog_addon.cli.main import main
from frog_addon.model import presets
from frog_addon.model.spec import spec_to_dict
from frog_addon.sim import mjcf, variants


def knee_arms_mm(spec):
    compiled = mjcf.build_model(spec, "muscle")
    data = mjcf.initial_data(compiled)
    arms = mjcf.tendon_jacobian(compiled.model, data)
    dof = compiled.model.joint("knee.L").dofadr[0]
    return {
        m: 1000 * arms[compiled.model.tendon(m).id, dof]
        for m in ("knee_extensor.L", "knee_flexor.L")
    }


def differences(a, b, path=""):
    """The paths at which two JSON-like documents differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [p for key in a.keys() | b.keys()
                for p in differences(a.get(key), b.get(key), f"{path}.{key}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [p for i, (x, y) in enumerate(zip(a, b, strict=True))
                for p in differences(x, y, f"{path}[{i}]")]
    return [] if a == b else [path]


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
def test_paper_differs_from_paper_v1_in_what_docs_model_md_lists(mode):
    new = spec_to_dict(variants.preset("paper", mode))["spec"]
    old = spec_to_dict(variants.preset("paper-v1", mode))["spec"]
    knee_extensors = [i for i, m in enumerate(old["muscles"]) if m["name"] in
                      presets.KNEE_EXTENSORS]
    # a point's coordinates count as one difference
    changed = sorted({path.split(".position_m")[0] for path in differences(new, old)})
    expected = sorted(
        [".name", ".servo_limit"]
        + [f".muscles[{i}].{field}" for i in knee_extensors
           for field in ("elastic_k_per_m", "viscous_b_s_per_m")]
        + [f".muscles[{i}].path[2]" for i in knee_extensors]  # the insertion
    )
    assert changed == expected
    assert (new["name"], new["servo_limit"]) == ("paper_frog_v2", "muscle-envelope")
    assert (old["name"], old["servo_limit"]) == ("paper_frog", "constant")


def test_the_longer_knee_lever_lengthens_only_the_knee_extensors_arm():
    before, after = knee_arms_mm(presets.paper_frog_v1()), knee_arms_mm(presets.paper_frog())
    assert before["knee_extensor.L"] == pytest.approx(2.88, abs=0.01)
    assert after["knee_extensor.L"] == pytest.approx(4.33, abs=0.01)
    assert after["knee_flexor.L"] == pytest.approx(before["knee_flexor.L"], abs=1e-9)
    longer = presets.with_longer_knee_lever(presets.paper_frog_v1())
    assert longer.muscles == presets.paper_frog().muscles


def test_the_servo_limit_changes_nothing_in_muscle_mode():
    constant = presets.paper_frog()
    constant.servo_limit = "constant"
    assert mjcf.build_model(constant).xml == mjcf.build_model(presets.paper_frog()).xml


def test_an_unknown_preset_is_refused_with_the_known_ones():
    assert list(variants.PRESETS) == ["paper", "paper-v1"]  # what Create Paper Frog offers
    with pytest.raises(ValueError, match="paper-v1"):
        variants.preset("paper-v3")


@pytest.mark.parametrize("name", ["paper", "paper-v1"])
def test_cli_writes_the_preset_by_name(tmp_path, name):
    out = tmp_path / "frog.json"
    assert main(["spec", "--preset", name, "-o", str(out)]) == 0
    assert json.loads(out.read_text()) == spec_to_dict(variants.preset(name))
