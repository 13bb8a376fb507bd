//! Scalar root finders for `solve` expressions, written as state machines: the caller
//! evaluates the residual wherever the machine asks and feeds the value back. The VM runs
//! one machine per lane in lockstep, so every lane sees exactly the sequence of points a
//! scalar run would (bit-identical results), and a lane that has finished simply stops
//! asking.
//!
//! - [`Brent`]: Brent's method (inverse quadratic interpolation and secant steps, guarded
//!   by bisection) on a bracket `[lo, hi]` whose ends have residuals of opposite signs.
//!   Brent, *Algorithms for Minimization without Derivatives* (1973), ch. 4.
//! - [`Newton`]: Newton's method from a guess, with the exact derivative the checker
//!   compiled alongside the residual.
//!
//! Both stop on a step no larger than the tolerance (default: the rounding of the iterate,
//! 2 eps |x|), on a residual of exactly zero, or fail after the iteration cap. Nothing
//! depends on timing or on the thread, so results are deterministic.

/// What a machine wants next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Next {
    /// Evaluate the residual (and, for Newton, its derivative) at this point.
    Eval(f64),
    /// The root.
    Done(f64),
    Fail(Failure),
}

/// Why a solve failed, with the two numbers its diagnostic shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// The residuals at the two ends of the bracket have the same sign: (f(lo), f(hi)).
    NoBracket(f64, f64),
    /// The cap was reached: (last iterate, its residual).
    NotConverged(f64, f64),
    /// Newton's derivative vanished or is not finite: (iterate, derivative).
    FlatDerivative(f64, f64),
    /// The residual is not finite at a point the method had to evaluate: (point, residual).
    NonFinite(f64, f64),
}

impl Failure {
    /// The code a status slot holds (0 is success).
    pub fn code(&self) -> f64 {
        match self {
            Failure::NoBracket(..) => 1.0,
            Failure::NotConverged(..) => 2.0,
            Failure::FlatDerivative(..) => 3.0,
            Failure::NonFinite(..) => 4.0,
        }
    }
    pub fn values(&self) -> (f64, f64) {
        match *self {
            Failure::NoBracket(a, b) | Failure::NotConverged(a, b) | Failure::FlatDerivative(a, b) | Failure::NonFinite(a, b) => (a, b),
        }
    }
    /// The failure a status slot and its two values describe.
    pub fn from_code(code: f64, a: f64, b: f64) -> Option<Failure> {
        Some(match code as u8 {
            1 => Failure::NoBracket(a, b),
            2 => Failure::NotConverged(a, b),
            3 => Failure::FlatDerivative(a, b),
            4 => Failure::NonFinite(a, b),
            _ => return None,
        })
    }
}

/// The smallest step either method takes seriously at `x`: the tolerance asked for, or
/// twice the rounding of `x`.
fn step_tolerance(x: f64, tol: f64) -> f64 {
    2.0 * f64::EPSILON * x.abs() + 0.5 * tol
}

#[derive(Clone, Copy, Debug)]
enum Phase {
    Lo,
    Hi,
    Iterate,
}

/// Brent's method on `[lo, hi]`.
#[derive(Clone, Copy, Debug)]
pub struct Brent {
    phase: Phase,
    lo: f64,
    hi: f64,
    /// `b` is the best estimate, `c` the other end of the bracket, `a` the previous `b`.
    a: f64,
    b: f64,
    c: f64,
    fa: f64,
    fb: f64,
    fc: f64,
    /// The last step and the one before it (the interpolation must keep shrinking them).
    d: f64,
    e: f64,
    tol: f64,
    left: u32,
}

impl Brent {
    /// A machine for `[lo, hi]` (either order), asking first for `f(lo)`.
    pub fn new(lo: f64, hi: f64, tol: f64, max_iter: u32) -> (Brent, Next) {
        let m = Brent {
            phase: Phase::Lo,
            lo,
            hi,
            a: lo,
            b: hi,
            c: hi,
            fa: f64::NAN,
            fb: f64::NAN,
            fc: f64::NAN,
            d: 0.0,
            e: 0.0,
            tol: tol.max(0.0),
            left: max_iter,
        };
        let first = if lo.is_finite() && hi.is_finite() { Next::Eval(lo) } else { Next::Fail(Failure::NoBracket(f64::NAN, f64::NAN)) };
        (m, first)
    }

    /// Takes the residual at the point last asked for.
    pub fn feed(&mut self, fx: f64) -> Next {
        match self.phase {
            Phase::Lo => {
                if !fx.is_finite() {
                    return Next::Fail(Failure::NonFinite(self.lo, fx));
                }
                self.fa = fx;
                self.phase = Phase::Hi;
                Next::Eval(self.hi)
            }
            Phase::Hi => {
                if !fx.is_finite() {
                    return Next::Fail(Failure::NonFinite(self.hi, fx));
                }
                self.fb = fx;
                if self.fa == 0.0 {
                    return Next::Done(self.lo);
                }
                if self.fb == 0.0 {
                    return Next::Done(self.hi);
                }
                if (self.fa > 0.0) == (self.fb > 0.0) {
                    return Next::Fail(Failure::NoBracket(self.fa, self.fb));
                }
                self.c = self.a;
                self.fc = self.fa;
                self.d = self.b - self.a;
                self.e = self.d;
                self.phase = Phase::Iterate;
                self.step()
            }
            Phase::Iterate => {
                if !fx.is_finite() {
                    return Next::Fail(Failure::NonFinite(self.b, fx));
                }
                self.fb = fx;
                if (self.fb > 0.0) == (self.fc > 0.0) {
                    // The root is between a and b now: the old best end becomes the far end.
                    self.c = self.a;
                    self.fc = self.fa;
                    self.d = self.b - self.a;
                    self.e = self.d;
                }
                self.step()
            }
        }
    }

    /// One iteration from the current bracket [b, c]: a converged `b`, or the next point.
    fn step(&mut self) -> Next {
        if self.fc.abs() < self.fb.abs() {
            // Keep the better end in b.
            self.a = self.b;
            self.b = self.c;
            self.c = self.a;
            self.fa = self.fb;
            self.fb = self.fc;
            self.fc = self.fa;
        }
        let tol1 = step_tolerance(self.b, self.tol);
        let half = 0.5 * (self.c - self.b);
        if half.abs() <= tol1 || self.fb == 0.0 {
            return Next::Done(self.b);
        }
        if self.left == 0 {
            return Next::Fail(Failure::NotConverged(self.b, self.fb));
        }
        self.left -= 1;
        let bisect = half;
        if self.e.abs() >= tol1 && self.fa.abs() > self.fb.abs() {
            let s = self.fb / self.fa;
            let (mut p, mut q);
            if self.a == self.c {
                // Two points: the secant.
                p = 2.0 * half * s;
                q = 1.0 - s;
            } else {
                // Three points: inverse quadratic interpolation.
                let qa = self.fa / self.fc;
                let r = self.fb / self.fc;
                p = s * (2.0 * half * qa * (qa - r) - (self.b - self.a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            // Accept the interpolation only inside the bracket and only if it shrinks fast
            // enough; otherwise bisect.
            if 2.0 * p < (3.0 * half * q - (tol1 * q).abs()).min((self.e * q).abs()) {
                self.e = self.d;
                self.d = p / q;
            } else {
                self.d = bisect;
                self.e = bisect;
            }
        } else {
            self.d = bisect;
            self.e = bisect;
        }
        self.a = self.b;
        self.fa = self.fb;
        self.b += if self.d.abs() > tol1 { self.d } else { tol1.copysign(half) };
        Next::Eval(self.b)
    }
}

/// Newton's method from a guess.
#[derive(Clone, Copy, Debug)]
pub struct Newton {
    x: f64,
    tol: f64,
    left: u32,
}

impl Newton {
    pub fn new(guess: f64, tol: f64, max_iter: u32) -> (Newton, Next) {
        let first = if guess.is_finite() { Next::Eval(guess) } else { Next::Fail(Failure::NonFinite(guess, f64::NAN)) };
        (Newton { x: guess, tol: tol.max(0.0), left: max_iter }, first)
    }

    /// Takes the residual and its derivative at the point last asked for.
    pub fn feed(&mut self, fx: f64, dfx: f64) -> Next {
        if !fx.is_finite() {
            return Next::Fail(Failure::NonFinite(self.x, fx));
        }
        if fx == 0.0 {
            return Next::Done(self.x);
        }
        if dfx == 0.0 || !dfx.is_finite() {
            return Next::Fail(Failure::FlatDerivative(self.x, dfx));
        }
        if self.left == 0 {
            return Next::Fail(Failure::NotConverged(self.x, fx));
        }
        self.left -= 1;
        let step = fx / dfx;
        let next = self.x - step;
        if step.abs() <= step_tolerance(next, self.tol) {
            return Next::Done(next);
        }
        self.x = next;
        Next::Eval(next)
    }
}

/// Runs a machine to the end on a plain function (tests, and constants folded when a
/// study is checked).
pub fn brent(f: impl Fn(f64) -> f64, lo: f64, hi: f64, tol: f64, max_iter: u32) -> Result<f64, Failure> {
    let (mut m, mut next) = Brent::new(lo, hi, tol, max_iter);
    loop {
        match next {
            Next::Eval(x) => next = m.feed(f(x)),
            Next::Done(x) => return Ok(x),
            Next::Fail(why) => return Err(why),
        }
    }
}

pub fn newton(f: impl Fn(f64) -> (f64, f64), guess: f64, tol: f64, max_iter: u32) -> Result<f64, Failure> {
    let (mut m, mut next) = Newton::new(guess, tol, max_iter);
    loop {
        match next {
            Next::Eval(x) => {
                let (fx, dfx) = f(x);
                next = m.feed(fx, dfx);
            }
            Next::Done(x) => return Ok(x),
            Next::Fail(why) => return Err(why),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_roots_to_rounding() {
        let r = brent(|x| x * x - 2.0, 0.0, 2.0, 0.0, 100).unwrap();
        assert!((r - std::f64::consts::SQRT_2).abs() <= 2.0 * f64::EPSILON * r);
        // Reversed bracket, transcendental residual.
        let r = brent(|x| x.cos() - x, 1.0, 0.0, 0.0, 100).unwrap();
        assert!((r.cos() - r).abs() < 1e-15);
        // A root at an end.
        assert_eq!(brent(|x| x - 1.0, 1.0, 3.0, 0.0, 100), Ok(1.0));
    }

    #[test]
    fn brent_reports_a_missing_bracket_and_the_cap() {
        assert_eq!(brent(|x| x * x + 1.0, -1.0, 2.0, 0.0, 100), Err(Failure::NoBracket(2.0, 5.0)));
        assert!(matches!(brent(|x| x.powi(3) - 0.3, 0.0, 1.0, 0.0, 2), Err(Failure::NotConverged(..))));
        assert!(matches!(brent(|x| if x > 0.5 { f64::NAN } else { x - 0.7 }, 0.0, 1.0, 0.0, 100), Err(Failure::NonFinite(1.0, _))));
    }

    #[test]
    fn brent_honours_a_tolerance() {
        let tight = brent(|x| x.exp() - 3.0, 0.0, 2.0, 0.0, 100).unwrap();
        let loose = brent(|x| x.exp() - 3.0, 0.0, 2.0, 1e-3, 100).unwrap();
        assert!((loose - tight).abs() <= 1e-3);
    }

    #[test]
    fn brent_bisects_where_interpolation_would_crawl() {
        // A residual flat on one side: interpolation alone would creep; the guard bisects.
        let r = brent(|x| if x < 0.3 { -1.0 } else { x - 0.3 + 1e-9 }, 0.0, 1.0, 0.0, 200).unwrap();
        assert!((r - (0.3 - 1e-9)).abs() < 1e-12 || (r - 0.3).abs() < 1e-9);
    }

    #[test]
    fn newton_converges_quadratically_and_fails_honestly() {
        let r = newton(|x| (x * x - 2.0, 2.0 * x), 1.0, 0.0, 50).unwrap();
        assert!((r - std::f64::consts::SQRT_2).abs() <= 2.0 * f64::EPSILON * r);
        assert_eq!(newton(|x| (x * x + 1.0, 2.0 * x), 0.0, 0.0, 50), Err(Failure::FlatDerivative(0.0, 0.0)));
        // x^(1/3) sends Newton away from the root: it never settles.
        let cube = |x: f64| (x.cbrt(), 1.0 / (3.0 * x.cbrt() * x.cbrt()));
        assert!(matches!(newton(cube, 1.0, 0.0, 20), Err(Failure::NotConverged(..) | Failure::NonFinite(..))));
    }

    #[test]
    fn failure_codes_round_trip() {
        for f in
            [Failure::NoBracket(1.0, 2.0), Failure::NotConverged(3.0, 4.0), Failure::FlatDerivative(5.0, 6.0), Failure::NonFinite(7.0, 8.0)]
        {
            let (a, b) = f.values();
            assert_eq!(Failure::from_code(f.code(), a, b), Some(f));
        }
    }
}
