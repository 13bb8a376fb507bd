//! Property tests: generated and truncated inputs never panic or hang the front end, every
//! diagnostic points inside its file, and unit conversion is consistent.

use proptest::prelude::*;

const TOKENS: &[&str] = &[
    "model a.b ",
    "geometry g ",
    "mission m ",
    "pipeline p ",
    "study s ",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ",",
    "=",
    "+",
    "-",
    "*",
    "/",
    "^",
    "<=",
    "==",
    " and ",
    " or ",
    " not ",
    " if ",
    " then ",
    " else ",
    " as J because \"r\" ",
    " in x: m ",
    " out y: m/s ",
    " let z = ",
    " start (0 m, 0 m) ",
    " climb to (0 m, 10 m) in 1 min ",
    " hover for 5 s ",
    " state q: kg = 1 kg ",
    " stage t = a.b { x = 1 m } ",
    " rate q = ",
    " output o = last(",
    " integrator euler step 1 s ",
    " run p on g over m ",
    " use a.b ",
    " import \"nowhere.rdaa\" ",
    "1",
    "0",
    "2.5e3",
    "1e999",
    " kg",
    " m/s^2",
    " [Pa*s]",
    " degC",
    " ft",
    " x",
    " y",
    " geometry.mass",
    " leg.speed",
    " sqrt(",
    " sind(",
    "\n",
    "//c\n",
    "/*",
    "*/",
    "\"",
    "ρ",
    "µm",
    "°",
];

fn check_text(text: &str) -> Vec<rdaa::diag::Diagnostic> {
    let search = rdaa::loader::SearchPath::new(&[], None);
    let (world, mut diags) = rdaa::loader::load_text("gen.rdaa", text, &search);
    let (_s, more) = rdaa::check::study(&world, None);
    diags.extend(more);
    for d in &diags {
        assert_ne!(d.code, "E0001", "internal error on {text:?}");
        if let Some(sp) = d.span {
            let len = world.sources.get(sp.file).text.len() as u32;
            assert!(sp.start <= sp.end && sp.end <= len, "span {sp:?} outside its file for {text:?}");
        }
    }
    // Rendering must not panic either (character columns, odd bytes).
    let _ = rdaa::diag::render(&world.sources, &diags);
    diags
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn token_soup_never_panics(toks in proptest::collection::vec(0..TOKENS.len(), 0..60)) {
        let text: String = toks.iter().map(|i| TOKENS[*i]).collect();
        check_text(&text);
    }

    #[test]
    fn arbitrary_strings_never_panic(s in "\\PC{0,200}") {
        check_text(&s);
    }

    #[test]
    fn truncated_repository_files_never_panic(file in 0usize..64, cut in 0.0f64..1.0) {
        let files = repo_files();
        let text = &files[file % files.len()];
        let mut at = (text.len() as f64 * cut) as usize;
        while !text.is_char_boundary(at) { at -= 1; }
        check_text(&text[..at]);
    }

    #[test]
    fn unit_scales_compose(v in -1e6f64..1e6) {
        // `v km` is 1000 `v m`, `v min` is 60 `v s`, and `v kg/m^3` equals `v [g/L]`.
        let km = rdaa::unit_expr::parse_unit_text("km").unwrap();
        let m = rdaa::unit_expr::parse_unit_text("m").unwrap();
        prop_assert_eq!(v * km.scale, v * 1000.0 * m.scale);
        let a = rdaa::unit_expr::parse_unit_text("kg/m^3").unwrap();
        let b = rdaa::unit_expr::parse_unit_text("g/L").unwrap();
        prop_assert_eq!(a.dim, b.dim);
        prop_assert!((a.scale - b.scale).abs() < 1e-15);
    }
}

fn repo_files() -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for d in ["studies", "models/thesis", "missions/thesis", "geometries"] {
        let mut v: Vec<_> = std::fs::read_dir(root.join(d)).unwrap().flatten().map(|e| e.path()).collect();
        v.sort();
        for p in v {
            if p.extension().is_some_and(|e| e == "rdaa") {
                out.push(std::fs::read_to_string(p).unwrap());
            }
        }
    }
    out
}

#[test]
fn deep_nesting_and_long_chains_are_diagnosed() {
    let deep = format!("geometry g {{ x = {}1{} }}", "(".repeat(100_000), ")".repeat(100_000));
    let d = check_text(&deep);
    assert!(d.iter().any(|d| d.code == "E0004"), "{d:?}");
    let chain = format!("geometry g {{ x = 1{} }}", " + 1".repeat(100_000));
    let d = check_text(&chain);
    assert!(d.iter().any(|d| d.code == "E0006"), "{:?}", d.iter().map(|d| d.code).collect::<Vec<_>>());
    let pow = format!("geometry g {{ x = 2{} }}", "^2".repeat(100_000));
    let d = check_text(&pow);
    assert!(!d.is_empty());
    for n in [2_000, 15_000, 40_000] {
        let pow = format!("model t.f {{\n out y: 1\n y = {}1\n}}", "2^".repeat(n));
        let d = check_text(&pow);
        assert!(d.iter().any(|d| matches!(d.code, "E0006" | "E0005")), "{n} chained ^: {:?}", d.iter().map(|d| d.code).collect::<Vec<_>>());
        let ifs = format!("model t.f {{\n out y: 1\n y = {}0\n}}", "if true then 1 else ".repeat(n));
        let d = check_text(&ifs);
        assert!(d.iter().any(|d| matches!(d.code, "E0006" | "E0005")), "{n} nested if: {:?}", d.iter().map(|d| d.code).collect::<Vec<_>>());
    }
    let neg = format!("geometry g {{ x = {}1 }}", "-".repeat(100_000));
    let d = check_text(&neg);
    assert!(d.iter().any(|d| d.code == "E0006"), "{:?}", d.iter().map(|d| d.code).collect::<Vec<_>>());
}

#[test]
fn huge_and_malformed_numbers() {
    let d = check_text("geometry g { x = 1e999 }");
    assert!(d.iter().any(|d| d.code == "E0102"));
    let long = format!("geometry g {{ x = {} }}", "9".repeat(5000));
    let d = check_text(&long);
    assert!(d.iter().any(|d| d.code == "E0102"), "a 5000-digit number overflows f64");
    check_text("geometry g { x = 1.2.3 }");
    check_text("geometry g { x = 1e }");
}

/// A random straight-line program over `INPUTS` input slots: each op reads earlier slots,
/// mostly the one just written (so the register forms and the reordering of `vm::fuse` get
/// exercised), and writes the next slot. With `reuse`, some ops overwrite an earlier
/// temporary instead, so the list is not in single-assignment form (`fuse` must then keep
/// the order, and still fuse correctly).
fn random_program(spec: &[(u8, u8, u8, u8)], reuse: bool) -> Vec<rdaa::vm::Op> {
    use rdaa::vm::{Bin, Op, Un};
    let mut ops = Vec::new();
    let mut next = INPUTS as u32;
    for &(kind, a, b, c) in spec {
        // Operand choice: 0..3 is the last slot written, otherwise any earlier slot.
        let pick = |sel: u8| if sel % 4 < 2 || next == 0 { next.saturating_sub(1) } else { sel as u32 % next };
        let (x, y, z) = (pick(a), pick(b), pick(c));
        let overwrite = reuse && kind % 12 != 11 && kind >= 200 && next > INPUTS as u32;
        if overwrite {
            let d = INPUTS as u32 + c as u32 % (next - INPUTS as u32);
            ops.push(match kind % 3 {
                0 => Op::Add(d, x, y),
                1 => Op::Mul(d, y, x),
                _ => Op::Sub(d, x, y),
            });
            continue;
        }
        let d = next;
        let op = match kind % 12 {
            0 => Op::Add(d, x, y),
            1 => Op::Sub(d, x, y),
            2 => Op::Mul(d, x, y),
            3 => Op::Div(d, x, y),
            4 => Op::Mul(d, x, x),
            5 => Op::Un(Un::Sqrt, d, x),
            6 => Op::Un(Un::Neg, d, x),
            7 => Op::Bin(Bin::Min, d, x, y),
            8 => Op::Select(d, x, y, z),
            9 => Op::Sub(d, y, x),
            10 => Op::Div(d, y, x),
            _ => {
                // A comparison and the select that reads it (a clamp when z is x).
                ops.push(Op::Bin(Bin::Le, d, x, y));
                next += 1;
                Op::Select(d + 1, d, if c % 2 == 0 { x } else { z }, if c % 2 == 0 { z } else { x })
            }
        };
        ops.push(op);
        next += 1;
    }
    ops
}

const INPUTS: usize = 5;

fn input_values(sel: &[u8]) -> Vec<f64> {
    const SPECIAL: [f64; 10] = [0.0, -0.0, 1.0, -2.5, 3.0e-300, 7.25, f64::NAN, f64::INFINITY, -1.0e10, 0.5];
    sel.iter().map(|&i| SPECIAL[i as usize % SPECIAL.len()]).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Fusion (pairing, reordering, register operands) never changes a bit of any value the
    /// fused code writes, in the scalar path or the 8-lane path.
    #[test]
    fn fused_code_computes_the_same_bits(
        spec in proptest::collection::vec((0u8..255, 0u8..255, 0u8..255, 0u8..255), 1..40),
        inputs in proptest::collection::vec(0u8..10, INPUTS),
        kept in 0usize..2,
        reuse: bool,
    ) {
        use rdaa::vm::{fuse, Code, LANES};
        let ops = random_program(&spec, reuse);
        let slots = ops.iter().map(|o| o.dst() as usize + 1).max().unwrap_or(INPUTS).max(INPUTS);
        let mut init = vec![0.0; slots];
        init[..INPUTS].copy_from_slice(&input_values(&inputs));
        let mut plain = init.clone();
        Code::new(ops.clone()).run(&mut plain, &[]);
        // kept = 1: every slot is read elsewhere, so no comparison is paired away.
        let fused = fuse(ops.clone(), &std::sync::Arc::new(rdaa::vm::Tables::default()), &|_| kept);
        let mut fast = init.clone();
        fused.run(&mut fast, &[]);
        let mut lanes = vec![[0.0; LANES]; slots];
        for (l, v) in lanes.iter_mut().zip(&init) {
            *l = [*v; LANES];
        }
        fused.run_lanes(&mut lanes, &[]);
        for d in fused.ops().iter().flat_map(|op| rdaa::vm::writes(op, &rdaa::vm::NO_TABLES)) {
            let d = d as usize;
            prop_assert!(same(plain[d], fast[d]), "slot {} of\n{:?}\nfused to\n{:?}", d, ops, fused.ops());
            prop_assert!(lanes[d].iter().all(|&v| same(v, plain[d])), "lanes, slot {} of\n{:?}\nfused to\n{:?}", d, ops, fused.ops());
        }
        // Only comparison + select pairs and product pairs merge; nothing else is dropped.
        let pairs = fused.ops().iter().filter(|o| matches!(o, rdaa::vm::Op::CmpSelect(..) | rdaa::vm::Op::CmpSelectR(..))).count();
        let products = fused.ops().iter().filter(|o| matches!(o, rdaa::vm::Op::MulR2(..))).count();
        prop_assert_eq!(fused.ops().len() + pairs + products, ops.len());
        if kept == 1 {
            prop_assert_eq!(pairs, 0);
        }
    }
}

/// The same bits, or both NaN: IEEE 754 leaves NaN payloads and signs open, LLVM commutes
/// additions and products freely, and every NaN is written as `NaN` in the outputs.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Valid input under the 8 MiB limit is not refused for its size: pest's effort budget
/// (E0005) grows with the tokens and bytes of the file, so a comment that nearly fills the
/// limit, or a long flat list, parses like a short one.
#[test]
fn long_comments_and_long_flat_lists_are_not_too_complex() {
    let head = "geometry g { mass = 1 kg }\n";
    for comment in [format!("// {}\n", "c".repeat((8 << 20) - 64)), format!("/* {} */\n", "c\n".repeat((4 << 20) - 64))] {
        let text = format!("{head}{comment}");
        assert!(text.len() <= 8 << 20);
        let d = check_text(&text);
        assert!(d.is_empty(), "{} bytes of comment: {:?}", comment.len(), d.iter().map(|d| d.code).collect::<Vec<_>>());
    }
    // Parsed and loaded only: checking 60,000 parameters is the checker's business.
    let params: String = (0..60_000).map(|i| format!("  p{i} = {i} m\n")).collect();
    let search = rdaa::loader::SearchPath::new(&[], None);
    let (world, d) = rdaa::loader::load_text("flat.rdaa", &format!("geometry flat {{\n  mass = 1 kg\n{params}}}\n"), &search);
    assert!(d.is_empty(), "60,000 parameters: {:?}", d.iter().map(|d| d.code).take(5).collect::<Vec<_>>());
    assert_eq!(world.geometries[0].item.params.len(), 60_001);
}

proptest! {
    /// Brent's method finds the root of any increasing cubic bracketed around it, to rounding
    /// (the residual changes sign within a few ulps of the answer), and Newton's method from
    /// the bracket's middle agrees with it where both converge.
    #[test]
    fn root_finders_find_bracketed_roots(root in -50.0f64..50.0, k in 0.01f64..100.0, c in 0.0f64..10.0, w in 0.1f64..30.0) {
        let f = |x: f64| k * (x - root) + c * (x - root).powi(3);
        let df = |x: f64| k + 3.0 * c * (x - root).powi(2);
        let (lo, hi) = (root - w, root + 0.7 * w);
        let b = rdaa::solver::brent(f, lo, hi, 0.0, 100).unwrap();
        prop_assert!((b - root).abs() <= 8.0 * f64::EPSILON * root.abs().max(1.0), "brent {} vs {}", b, root);
        if let Ok(n) = rdaa::solver::newton(|x| (f(x), df(x)), 0.5 * (lo + hi), 0.0, 100) {
            prop_assert!((n - b).abs() <= 8.0 * f64::EPSILON * root.abs().max(1.0), "newton {} vs brent {}", n, b);
        }
    }
}
