"""Materials from the registry's declared parameters: construction, access by name, switching
models, errors, and per-region materials through the scene JSON."""

import pytest

import softmanip


def test_every_model_declares_its_parameters():
    for model in softmanip.material_models():
        params = softmanip.material_parameters(model)
        assert params, model
        m = softmanip.Material(model=model)
        assert m.parameters == [p["name"] for p in params]
        assert m.values == [p["default"] for p in params]
        for p in params:
            assert m[p["name"]] == p["default"]
            assert p["unit"] and p["description"] and p["bounds"].startswith(">")
    with pytest.raises(ValueError, match="unknown material model 'rubber'"):
        softmanip.material_parameters("rubber")


def test_mu_kappa_and_generic_access():
    m = softmanip.Material(700.0, 1900.0, "stvk")
    assert (m.mu, m.kappa, m.model) == (700.0, 1900.0, "stvk")
    m["kappa"] = 2500.0
    assert m.kappa == 2500.0 and m.values == [700.0, 2500.0]
    m.model = "neo-hookean"  # keeps the parameters of the same name
    assert m.values == [700.0, 2500.0]
    mr = softmanip.Material(model="mooney-rivlin", c10=300.0, kappa=5000.0)
    assert mr.parameters == ["c10", "c01", "kappa"]
    assert mr["c10"] == 300.0 and mr.kappa == 5000.0 and mr["c01"] == 128.0
    with pytest.raises(AttributeError, match="no parameter 'mu'"):
        mr.mu
    with pytest.raises(KeyError):
        mr["mu"]
    with pytest.raises(TypeError, match="no parameter 'c10'"):
        softmanip.Material(model="stvk", c10=1.0)
    with pytest.raises(ValueError, match="has 3 parameters, got 2 values"):
        softmanip.Material(model="mooney-rivlin", values=[1.0, 2.0])
    assert repr(mr) == "Material(c10=300, c01=128, kappa=5000, model='mooney-rivlin')"


def test_scene_material_round_trip_and_errors():
    s = softmanip.Scene.from_dict({"material": {"model": "mooney-rivlin", "c10": 200, "c01": 50, "kappa": 3000}})
    assert s.material.values == [200.0, 50.0, 3000.0]
    assert s.to_dict()["material"] == {"model": "mooney-rivlin", "c10": 200.0, "c01": 50.0, "kappa": 3000.0}
    with pytest.raises(ValueError, match=r"^/material/c01: must be >= 0"):
        softmanip.Scene.from_dict({"material": {"model": "mooney-rivlin", "c01": -1}})
    with pytest.raises(ValueError, match=r"^/material/mu: unknown key 'mu'.*parameter of 'neo-hookean'"):
        softmanip.Scene.from_dict({"material": {"model": "mooney-rivlin", "mu": 1}})


def test_regions_through_the_scene_json(root):
    s = softmanip.Scene.load(str(root / "scenes" / "pneunet-layer.json"))
    d = s.to_dict()
    assert len(d["materials"]) == 1 and d["materials"][0]["mu"] == 20480.0
    assert softmanip.Scene.from_dict(d).to_dict() == d
    sim = softmanip.Simulator(s)
    r = sim.statics([200.0] * 6)
    assert r.converged
    with pytest.raises(ValueError, match=r"^/materials/0/box: box selects no triangle"):
        softmanip.Scene.from_dict({"materials": [{"box": [[5, 5], [6, 6]], "mu": 1}]})


def test_material_regions_in_code(root):
    s = softmanip.Scene.load(str(root / "scenes" / "pneunet-layer.json"))
    (mat, tris), = s.material_regions
    assert mat.mu == 20480.0 and len(tris) > 0
    plain = softmanip.Scene.load(str(root / "scenes" / "pneumatic-actuator.json"))
    assert plain.material_regions == []
    plain.material_regions = [(softmanip.Material(20480.0, 81920.0), tris)]
    assert plain.to_dict()["materials"] == s.to_dict()["materials"]
    plain.material_regions = [(softmanip.Material(1.0, 1.0), [])]
    with pytest.raises(ValueError, match=r"^/materials/0: selects no triangle"):
        plain.validate()
