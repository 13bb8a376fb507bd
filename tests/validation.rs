//! Bundled models against published reference cases (the data and its source are in
//! `data/validation/`).

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// `rotor.bem_linear` reproduces the CCBlade.jl propeller verification case at all 60
/// speeds: thrust within 1e-2 N and torque within 2e-3 N m, the rounding of the
/// aerodynamics4students spreadsheet the reference values come from. The study integrates
/// the module's per-station loads by rectangle sums, as the reference does
/// (`T = B sum(Np) dr`), and flies one 1-second cruise leg per speed.
#[test]
fn bem_linear_reproduces_the_ccblade_analytic_propeller() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("data/validation/ccblade_analytic.json")).unwrap();
    let case: serde_json::Value = serde_json::from_str(&text).unwrap();
    let e = &case["expected_V_1_to_60_m_s"];
    let num = |v: &serde_json::Value| v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<f64>>();
    let (speeds, thrust, torque) = (num(&e["V_m_s"]), num(&e["T_N"]), num(&e["Q_Nm"]));
    assert_eq!(speeds.len(), 60);
    assert_eq!(case["operating_point"]["rpm"].as_f64(), Some(2100.0));

    let mut mission = String::from("mission speeds {\n  start (0 m, 0 m, 0 m)\n");
    let mut x = 0.0;
    for v in &speeds {
        x += v;
        writeln!(mission, "  cruise to ({x} m, 0 m, 0 m) in 1 s").unwrap();
    }
    mission.push('}');
    let study = format!(
        r#"use rotor.bem_linear
{mission}
geometry prop {{ diameter = 1.6 m }}
pipeline bem {{
  let R = geometry.diameter / 2
  let r = linspace(R / 10, R, 11)
  stage rotor = rotor.bem_linear {{
    r = r, chord = fill(0.10 m, 11), twist = atan(1 m / (2 * pi * r)), blades = 2,
    rpm = 2100 / 1 min, V = leg.speed, rho = 1.225 kg/m^3, R_hub = R / 10, R_tip = R,
    cl_alpha = 6.2, alpha0 = 0, cd0 = 0.008, cd1 = -0.003, cd2 = 0.01, prandtl = 0
  }}
  output T = last(2 * sum(rotor.Np) * (r[1] - r[0])) [N]
  output Q = last(2 * sum(r * rotor.Tp) * (r[1] - r[0])) [N*m]
}}
study ccblade {{
  integrator euler step 1 s
  run bem on prop over speeds
}}
"#
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ccblade.rdaa");
    std::fs::write(&file, study).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_rdaa")).args(["run", "-q", "--out"]).arg(&out).arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut legs = csv::Reader::from_path(out.join("legs.csv")).unwrap();
    let header = legs.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (ct, cq) = (col("T"), col("Q"));
    let rows: Vec<csv::StringRecord> = legs.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 60);
    let mut worst = (0.0f64, 0.0f64);
    for (i, row) in rows.iter().enumerate() {
        let (t, q): (f64, f64) = (row[ct].parse().unwrap(), row[cq].parse().unwrap());
        assert!((t - thrust[i]).abs() <= 1e-2, "V = {} m/s: thrust {t} N, reference {} N", speeds[i], thrust[i]);
        assert!((q - torque[i]).abs() <= 2e-3, "V = {} m/s: torque {q} N m, reference {} N m", speeds[i], torque[i]);
        worst = (worst.0.max((t - thrust[i]).abs()), worst.1.max((q - torque[i]).abs()));
    }
    eprintln!("largest errors over 60 speeds: thrust {:.2e} N, torque {:.2e} N m", worst.0, worst.1);
}
