"""rdaa.Model against `rdaa eval --csv`: the same bits, and units checked."""

import csv
import json

import numpy as np
import pytest

import rdaa

# rotor.forward_flight's required inputs, in SI.
BASE = dict(rho=1.225, radius=0.19, blades=2, chord=0.03, tip_speed=150.0, V_h=10.0, f=0.01)


@pytest.fixture(scope="module")
def ff():
    return rdaa.Model("rotor.forward_flight")


def test_ports(ff):
    assert ff.inputs["rho"].unit == "kg/m^3"
    assert ff.inputs["kappa"].has_default and not ff.inputs["thrust"].has_default
    assert ff.outputs["power"].unit == "W"
    assert list(ff.outputs) == ["v_i", "mu", "P_induced", "P_profile", "P_parasite", "P_climb", "power"]


def test_numpy_equals_rdaa_eval_csv_bit_for_bit(ff, cli, tmp_path):
    rng = np.random.default_rng(7)
    n = 1001  # not a multiple of the 8 lanes
    cols = {
        "thrust": rng.uniform(5, 60, n),
        "rho": rng.uniform(0.9, 1.3, n),
        "V_h": rng.uniform(0, 25, n),
        "V_c": rng.uniform(-2, 4, n),
    }
    fixed = dict(radius=0.19, blades=2.0, chord=0.03, tip_speed=150.0, f=0.01)
    points = tmp_path / "points.csv"
    units = {"thrust": "N", "rho": "kg/m^3", "V_h": "m/s", "V_c": "m/s"}
    with open(points, "w", newline="") as fh:
        # `rdaa eval --csv` misreads CRLF line ends (csv.writer's default): see the report.
        w = csv.writer(fh, lineterminator="\n")
        w.writerow([f"{k} [{units[k]}]" for k in cols])
        for i in range(n):
            w.writerow([repr(float(cols[k][i])) for k in cols])
    args = ["radius=0.19 m", "blades=2", "chord=0.03 m", "tip_speed=150 m/s", "f=0.01 m^2"]
    out = cli("eval", "rotor.forward_flight", *args, "--csv", points)
    rows = list(csv.reader(out.stdout.splitlines()))
    header, rows = rows[0], rows[1:]
    assert len(rows) == n
    got = ff(**cols, **fixed)
    for j, h in enumerate(header):
        name, unit = h.split(" [")
        assert unit.rstrip("]") == ff.outputs[name].unit
        want = np.array([float(r[j]) for r in rows])
        assert got[name].shape == (n,)
        # The outputs of rotor.forward_flight are SI units, so the CLI's values are SI.
        assert ff.outputs[name].scale == 1.0
        assert np.array_equal(got[name].view(np.uint64), want.view(np.uint64)), name


def test_scalars_give_floats_and_equal_the_array_path(ff):
    one = ff(thrust=25.2, **BASE)
    assert isinstance(one["power"], float)
    many = ff(thrust=np.array([25.2, 30.0]), **BASE)
    assert many["power"][0] == one["power"]


def test_broadcasting(ff):
    thrust = np.linspace(10, 40, 3)[:, None]
    speed = np.linspace(0, 20, 4)[None, :]
    out = ff(thrust=thrust, **{**BASE, "V_h": speed})
    assert out["power"].shape == (3, 4)
    assert out["power"][2, 1] == ff(thrust=float(thrust[2, 0]), **{**BASE, "V_h": float(speed[0, 1])})["power"]


def test_units_are_converted(ff):
    si = ff(thrust=25.2, **{**BASE, "radius": 0.19})["power"]
    assert ff(thrust="25.2 N", **{**BASE, "radius": "190 mm"})["power"] == pytest.approx(si, rel=1e-15)
    assert ff(thrust=(25.2, "N"), **{**BASE, "radius": (190, "mm")})["power"] == pytest.approx(si, rel=1e-15)
    arr = ff(thrust=(np.array([25.2]), "N"), **{**BASE, "radius": (19, "cm")})["power"]
    assert arr[0] == pytest.approx(si, rel=1e-15)
    kmh = ff(thrust=25.2, **{**BASE, "V_h": (36, "km/h")})["power"]
    assert kmh == pytest.approx(ff(thrust=25.2, **BASE)["power"], rel=1e-12)


def test_wrong_dimension_is_refused(ff):
    with pytest.raises(ValueError, match=r"E0741"):
        ff(thrust="25 m", **BASE)
    with pytest.raises(ValueError, match=r"input `thrust` is"):
        ff(thrust=(25, "kg"), **BASE)
    with pytest.raises(ValueError, match="not a unit"):
        ff(thrust=(25, "furlongs"), **BASE)


def test_unknown_and_missing_inputs(ff):
    with pytest.raises(ValueError, match="did you mean `thrust`"):
        ff(thrust=1.0, thrus=1.0, **BASE)
    with pytest.raises(ValueError, match="needs thrust"):
        ff(**BASE)


def model_error(cli, module, models=None):
    """The StudyError of rdaa.Model(module), checked against what `rdaa eval` prints."""
    with pytest.raises(rdaa.StudyError) as info:
        rdaa.Model(module, models=models)
    e = info.value
    assert e.diagnostics and all(isinstance(d, rdaa.Diagnostic) for d in e.diagnostics)
    extra = ["--models", models] if models else []
    out = cli("eval", module, *extra, check=False)
    assert out.returncode in (1, 2)
    assert str(e) == out.stderr
    return e


def test_unknown_model_raises_study_error_with_its_diagnostic(cli):
    e = model_error(cli, "rotor.no_such_model")
    d = e.diagnostics[0]
    assert (d.code, d.severity, d.line) == ("E0206", "error", None)
    assert "rotor.no_such_model" in d.message and "--models" in d.hint


@pytest.fixture
def modules(tmp_path):
    """A folder of model modules with errors: a wrong dimension, a syntax error."""
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "bad.rdaa").write_text('model t.bad "a wrong dimension" {\n  in a: m\n  out x: s\n  x = a\n}\n')
    (tmp_path / "t" / "broken.rdaa").write_text("model t.broken {\n  in a: m\n  out x: m\n  x = a +\n}\n")
    return tmp_path


def test_a_module_with_a_dimension_error_gives_its_place(cli, modules):
    for module, models in [(str(modules / "t" / "bad.rdaa"), None), ("t.bad", str(modules))]:
        e = model_error(cli, module, models)
        assert [(d.code, d.line, d.column) for d in e.diagnostics] == [("E0428", 4, 7)]
        d = e.diagnostics[0]
        assert d.file.endswith("bad.rdaa") and "declared s but is assigned m" in d.message
        assert d.rendered in str(e)


def test_a_module_with_a_syntax_error_gives_its_place(cli, modules):
    e = model_error(cli, "t.broken", str(modules))
    assert [(d.code, d.line, d.column) for d in e.diagnostics] == [("E0100", 5, 1), ("E0208", None, None)]
    assert e.diagnostics[0].file.endswith("broken.rdaa")


def test_a_study_file_with_a_syntax_error_is_located():
    # Its syntax error, as `rdaa eval` reports it too (tests/fixtures/cli/025).
    with pytest.raises(rdaa.StudyError) as info:
        rdaa.Model("tests/fixtures/errors/001_missing_closing_brace.rdaa")
    assert [(d.code, d.line, d.column) for d in info.value.diagnostics] == [("E0100", 7, 1)]
    assert "--> tests/fixtures/errors/001_missing_closing_brace.rdaa:7:1" in str(info.value)


def test_a_models_folder_that_does_not_exist(cli, tmp_path):
    e = model_error(cli, "rotor.forward_flight", str(tmp_path / "none"))
    assert [d.code for d in e.diagnostics] == ["E0209"]


def test_a_file_that_defines_no_model_says_so():
    with pytest.raises(rdaa.StudyError, match="E0740") as info:
        rdaa.Model("studies/thesis.rdaa")
    assert "defines no model" in str(info.value)
    # It has no place in the file, but it is a diagnostic like the others.
    assert [(d.code, d.line) for d in info.value.diagnostics] == [("E0740", None)]


@pytest.fixture
def vehicle(tmp_path):
    """demo.vehicle: two demo.rotor stages, each with `require thrust_limit` (8 N bound on the
    front, the default 10 N on the rear), and one requirement of its own."""
    (tmp_path / "demo").mkdir()
    (tmp_path / "demo" / "rotor.rdaa").write_text(
        "model demo.rotor {\n  in thrust: N\n  in limit: N = 10 N\n  out power: W\n"
        "  power = thrust * 2 m/s\n  require thrust_limit: thrust <= limit\n}\n"
    )
    (tmp_path / "demo" / "vehicle.rdaa").write_text(
        "use demo.rotor\nmodel demo.vehicle {\n  in W: N\n  in front_share: 1\n  out power: W\n"
        "  stage front = demo.rotor { thrust = W * front_share, limit = 8 N }\n"
        "  stage rear = demo.rotor { thrust = W * (1 - front_share) }\n"
        "  power = front.power + rear.power\n  require light: W <= 15 N\n}\n"
    )
    return str(tmp_path)


REQUIRES = ["require.front.thrust_limit", "require.rear.thrust_limit", "require.light"]


def test_requirement_verdicts_are_those_of_rdaa_eval_json(cli, vehicle):
    m = rdaa.Model("demo.vehicle", models=vehicle)
    for W, share in [(10.0, 0.5), (14.0, 0.6), (16.0, 0.3), (12.0, 0.1)]:
        out = m(W=W, front_share=share)
        assert list(out) == ["power", *REQUIRES]
        assert all(type(out[r]) is bool for r in REQUIRES)
        j = json.loads(cli("eval", "demo.vehicle", "--models", vehicle, f"W={W} N", f"front_share={share}", "--json").stdout)
        assert {f"require.{k}": v for k, v in j["requirements"].items()} == {r: out[r] for r in REQUIRES}
        assert out["power"] == j["outputs"]["power"]["value"]
    # The cases above are not all alike: each requirement fails somewhere.
    assert m(W=16.0, front_share=0.3)["require.light"] is False
    assert m(W=14.0, front_share=0.6)["require.front.thrust_limit"] is False
    assert m(W=12.0, front_share=0.1)["require.rear.thrust_limit"] is False
    assert all(m(W=10.0, front_share=0.5)[r] for r in REQUIRES)


def test_requirement_verdicts_on_arrays_equal_rdaa_eval_csv(cli, vehicle, tmp_path):
    m = rdaa.Model("demo.vehicle", models=vehicle)
    rng = np.random.default_rng(3)
    n = 203  # not a multiple of the 8 lanes
    W, share = rng.uniform(5, 25, n), rng.uniform(0, 1, n)
    points = tmp_path / "points.csv"
    points.write_text("W [N],front_share [1]\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(W, share)))
    rows = list(csv.reader(cli("eval", "demo.vehicle", "--models", vehicle, "--csv", points).stdout.splitlines()))
    assert rows[0] == ["power [W]", *REQUIRES]
    got = m(W=W, front_share=share)
    for j, r in enumerate(REQUIRES, start=1):
        assert got[r].dtype == np.bool_ and got[r].shape == (n,)
        assert got[r].tolist() == [row[j] == "true" for row in rows[1:]], r
        assert 0 < got[r].sum() < n, f"{r} both holds and fails in the sample"
    # A broadcast grid keeps its shape, and each cell is its one-point call.
    grid = m(W=np.array([10.0, 16.0])[:, None], front_share=np.array([0.1, 0.5, 0.6])[None, :])
    assert grid["require.front.thrust_limit"].shape == (2, 3)
    assert grid["require.rear.thrust_limit"][0, 0] == m(W=10.0, front_share=0.1)["require.rear.thrust_limit"]
    pd = pytest.importorskip("pandas")
    frame = pd.DataFrame(got)
    assert list(frame.columns) == ["power", *REQUIRES] and frame[REQUIRES].dtypes.eq(bool).all()


def test_a_model_without_requirements_returns_outputs_only(ff):
    assert list(ff(thrust=25.2, **BASE)) == list(ff.outputs)
