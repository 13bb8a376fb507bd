//! How the checker's time grows with the size of its input, on the shapes a hostile review
//! found quadratic (issue 8, defect 7), in one process:
//!
//!     cargo bench --bench check
//!
//! For each shape it checks (and renders the diagnostics of) an input of n/4 and of n items,
//! best of 3 each, and prints the time ratio. Linear work gives about 4; quadratic, 16.

use std::time::Instant;

#[path = "../tests/support/large.rs"]
mod large;

fn time(text: &str) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            let search = rdaa::loader::SearchPath::new(&[], None);
            let (world, diags) = rdaa::loader::load_text("large.rdaa", text, &search);
            let checked = rdaa::check::everything(&world, None);
            let text = rdaa::diag::render(&world.sources, &[diags, checked.diags].concat());
            std::hint::black_box(text.len());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    println!("{:<22} {:>8} {:>10} {:>10} {:>7}", "shape", "n", "t(n/4) s", "t(n) s", "ratio");
    for (name, make, n) in large::ALL {
        let small = time(&make(n / 4));
        let big = time(&make(*n));
        println!("{name:<22} {n:>8} {small:>10.4} {big:>10.4} {:>7.2}", big / small);
    }
}
