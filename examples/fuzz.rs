//! A mutation fuzzer for parse + check that runs on the stable toolchain.
//!
//!     cargo run --release --example fuzz -- [ITERATIONS] [SEED]
//!
//! The corpus is every `.rdaa` file in the repository. Each input is a corpus file mutated a
//! few times (byte flips, deletions, duplications, splices, inserted tokens, deep nesting).
//! A panic, an internal-error diagnostic (E0001) or an input slower than one second is a
//! failure: the input is saved as `fuzz-failure-N.rdaa` and the run exits with status 1.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*: small, fast, and reproducible from the seed.
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const TOKENS: &[&str] = &[
    "(",
    ")",
    "{",
    "}",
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
    "!=",
    ".",
    ":",
    "\"",
    "\n",
    " model ",
    " in ",
    " out ",
    " let ",
    " geometry ",
    " mission ",
    " climb ",
    " hover ",
    " to ",
    " for ",
    " pipeline ",
    " state ",
    " stage ",
    " rate ",
    " output ",
    " study ",
    " run ",
    " on ",
    " over ",
    " with ",
    " as ",
    " because ",
    " if ",
    " then ",
    " else ",
    " and ",
    " not ",
    " use ",
    " import ",
    " extends ",
    " last(",
    " integral(",
    " end(",
    " 1e308 ",
    " 1e999 ",
    " 0 ",
    " 3.5 kg ",
    " 46 MJ/kg ",
    " 250 ft ",
    " m/s^2 ",
    " [Pa*s] ",
    " degC ",
    " ρ ",
    " µm ",
    " ° ",
    " sqrt(",
    " sind(",
    " atmosphere.density(",
    " leg.speed ",
    " geometry.mass ",
    " mass ",
    " x ",
    "//",
    "/*",
    "*/",
    "#",
    "\u{0}",
    "\u{FEFF}",
];

fn corpus(dir: &Path, out: &mut Vec<(PathBuf, String)>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if p.is_dir() && name != "target" && !name.starts_with('.') {
            corpus(&p, out);
        } else if name.ends_with(".rdaa") {
            if let Ok(t) = std::fs::read_to_string(&p) {
                out.push((p, t));
            }
        }
    }
}

fn floor_boundary(s: &[u8], i: usize) -> usize {
    i.min(s.len())
}

fn mutate(rng: &mut Rng, base: &str, other: &str) -> String {
    let mut b: Vec<u8> = base.as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = b.len();
        match rng.below(7) {
            0 if len > 0 => {
                let i = rng.below(len);
                b[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                let j = floor_boundary(&b, i + rng.below(64));
                b.drain(i..j);
            }
            2 if len > 0 => {
                let i = rng.below(len);
                let j = floor_boundary(&b, i + rng.below(64));
                let chunk = b[i..j].to_vec();
                let at = rng.below(b.len() + 1);
                b.splice(at..at, chunk);
            }
            3 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                let at = rng.below(len + 1);
                b.splice(at..at, t.iter().copied());
            }
            4 => {
                let o = other.as_bytes();
                if !o.is_empty() {
                    let i = rng.below(o.len());
                    let j = (i + rng.below(400)).min(o.len());
                    let at = rng.below(len + 1);
                    b.splice(at..at, o[i..j].iter().copied());
                }
            }
            5 => {
                let depth = 1 + rng.below(200);
                let at = rng.below(len + 1);
                let mut s = "(".repeat(depth);
                s.push('1');
                s.push_str(&")".repeat(rng.below(depth + 1)));
                b.splice(at..at, s.into_bytes());
            }
            _ => {
                let at = rng.below(len + 1);
                b.truncate(at);
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let iterations: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0x5eed_1234_abcd_0001);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    corpus(root, &mut files);
    assert!(!files.is_empty(), "no .rdaa corpus found");
    let search = rdaa::loader::SearchPath::new(&[], Some(root));
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = Rng(seed | 1);
    let mut failures = 0;
    let start = Instant::now();
    let mut slowest = (Duration::ZERO, String::new());
    for i in 0..iterations {
        let a = &files[rng.below(files.len())].1;
        let o = &files[rng.below(files.len())].1;
        let input = mutate(&mut rng, a, o);
        let t0 = Instant::now();
        let res = std::panic::catch_unwind(|| {
            let (world, mut diags) = rdaa::loader::load_text("fuzz.rdaa", &input, &search);
            let (_s, more) = rdaa::check::study(&world, None);
            diags.extend(more);
            let text = rdaa::diag::render(&world.sources, &diags);
            diags.iter().any(|d| d.code == "E0001") || text.is_empty() && !diags.is_empty()
        });
        let dt = t0.elapsed();
        if dt > slowest.0 {
            slowest = (dt, input.chars().take(80).collect());
        }
        let bad = match res {
            Ok(internal) => internal || dt > Duration::from_secs(1),
            Err(_) => true,
        };
        if bad {
            failures += 1;
            let name = format!("fuzz-failure-{failures}.rdaa");
            let _ = std::fs::write(&name, &input);
            eprintln!("iteration {i}: failure ({}), input saved to {name}", if res.is_err() { "panic" } else { "internal error or slow" });
            if failures >= 10 {
                break;
            }
        }
        if (i + 1) % 100_000 == 0 {
            eprintln!("{} inputs, {:.0}/s", i + 1, (i + 1) as f64 / start.elapsed().as_secs_f64());
        }
    }
    println!(
        "{iterations} inputs in {:.1} s, {failures} failures; slowest {:.1} ms: {:?}",
        start.elapsed().as_secs_f64(),
        slowest.0.as_secs_f64() * 1e3,
        slowest.1
    );
    std::process::exit(if failures > 0 { 1 } else { 0 });
}
