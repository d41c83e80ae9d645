//! ORIV, Algorithm 1 of the paper (SPEC.md section 3), in the canonical operation order of
//! [`crate::native`]'s module documentation.

use super::real::Real;
use super::shift::ShiftRegister;
use super::state::Dump;
use crate::avx::Avx;
use crate::plan::Plan;

/// The AR orders ORIV is compiled for, one update function each (the `--order` range): the loops
/// over n then have a constant length, as in the generated C, which is built for one n.
const MAX_ORDER: usize = 8;

/// Mirrors the generated `<Prefix>_Oriv` block. Matrices are row-major `Vec`s.
#[derive(Clone, Debug)]
pub struct Oriv<F: Real> {
    n: usize,
    m: usize,
    lag: usize,
    psi: F,
    guard: F,
    /// y(t) .. y(t - D - m); `History[0]` is the newest.
    pub history: ShiftRegister<F>,
    /// Consecutive valid differences, saturating at the window length D + m + 1.
    pub run: i32,
    /// P, n x n.
    pub p: Vec<F>,
    /// R = sum z phi^T, m x n.
    pub r: Vec<F>,
    /// rho = sum z y, m.
    pub rho: Vec<F>,
    /// Output: the estimate theta, n.
    pub theta: Vec<F>,
    /// Output: updates since the last restart.
    pub updates: u32,
    /// Output: a numerical fault (det zero, or a quantity beyond GUARD); no more updates until
    /// restart.
    pub fault: bool,
    /// The update runs as AVX code where the CPU has it ([`Oriv::update`]).
    avx: Option<Avx>,
}

impl<F: Real> Oriv<F> {
    /// A zero-initialised estimator, as a PLC instance starts (it is restarted before use).
    pub fn new(plan: &Plan) -> Self {
        let (n, m) = (plan.n, plan.m);
        assert!(
            (1..=MAX_ORDER).contains(&n),
            "AR order {n} outside 1..={MAX_ORDER} (Params rejects it)"
        );
        Oriv {
            n,
            m,
            lag: plan.lag,
            psi: F::from_f64(plan.params.psi()),
            guard: F::from_f64(plan.limits.guard),
            history: ShiftRegister::new(plan.window),
            run: 0,
            p: vec![F::ZERO; n * n],
            r: vec![F::ZERO; m * n],
            rho: vec![F::ZERO; m],
            theta: vec![F::ZERO; n],
            updates: 0,
            fault: false,
            avx: Avx::detect(),
        }
    }

    /// One call: `restart` first resets the whole state; then a valid `y` is pushed into the
    /// history and, once the window is full, one update is made. An invalid y empties the window.
    #[inline]
    pub fn step(&mut self, restart: bool, y: F, valid: bool) {
        if restart {
            self.restart();
        }
        if !valid {
            self.run = 0;
        } else if !self.fault {
            // History[i] := History[i - 1], i = D + m down to 1; History[0] := y.
            let w = self.history.size();
            self.history.push(y);
            if self.run < w as i32 {
                self.run += 1;
            }
            if self.run == w as i32 {
                self.update(y);
            }
        }
    }

    fn restart(&mut self) {
        let n = self.n;
        self.history.clear();
        self.run = 0;
        for i in 0..n {
            for j in 0..n {
                self.p[i * n + j] = if i == j { self.psi } else { F::ZERO };
            }
        }
        self.r.fill(F::ZERO);
        self.rho.fill(F::ZERO);
        self.theta.fill(F::ZERO);
        self.updates = 0;
        self.fault = false;
    }

    /// One update, through the copy of [`Oriv::update_n`] for this n, compiled for AVX where
    /// the CPU has it ([`crate::avx`]: the same bits).
    #[inline]
    fn update(&mut self, y: F) {
        match self.avx {
            Some(avx) => avx.run(
                #[inline(always)]
                || self.update_any(y),
            ),
            None => self.update_baseline(y),
        }
    }

    /// [`Oriv::update_any`] for any CPU (x86_64's SSE2).
    #[inline(never)]
    fn update_baseline(&mut self, y: F) {
        self.update_any(y);
    }

    #[inline(always)]
    fn update_any(&mut self, y: F) {
        match self.n {
            1 => self.update_n::<1>(y),
            2 => self.update_n::<2>(y),
            3 => self.update_n::<3>(y),
            4 => self.update_n::<4>(y),
            5 => self.update_n::<5>(y),
            6 => self.update_n::<6>(y),
            7 => self.update_n::<7>(y),
            8 => self.update_n::<8>(y),
            n => unreachable!("AR order {n} (checked in Oriv::new)"),
        }
    }

    /// One update for n = N. Every quantity that becomes a factor is checked against GUARD
    /// before it is used, so no product or sum can overflow, and det is checked before the
    /// divisions; a failed check is a numerical fault (module docs, ORIV steps 5 to 17).
    ///
    /// Each accumulator adds its terms in the canonical order; where one loop here fills
    /// several accumulators (eta[j] for every j, in one pass over k), each one still starts
    /// from 0.0 and takes its terms in increasing index order, so the bits are the ST's.
    #[inline(always)]
    fn update_n<const N: usize>(&mut self, y: F) {
        let g = self.guard;
        let within = |x: F| x.abs() <= g;
        let h = self.history.words();
        // z[k] = -History[D + 1 + k] is formed where it is used (`-hz`): the same value.
        let zh = &h[self.lag..self.lag + self.m];
        let r = self.r.as_chunks_mut::<N>().0;
        let rho = &mut self.rho[..];
        let p: &mut [[F; N]; N] = self.p.as_chunks_mut::<N>().0.try_into().unwrap();
        let theta: &mut [F; N] = self.theta.as_mut_slice().try_into().unwrap();

        let phi: [F; N] = std::array::from_fn(|j| -h[1 + j]);
        let mut zz = F::ZERO;
        let mut zr = F::ZERO;
        let mut eta = [F::ZERO; N];
        for ((&hz, rk), &rhok) in zh.iter().zip(r.iter()).zip(rho.iter()) {
            let zk = -hz;
            zz = zz + zk * zk;
            zr = zr + zk * rhok;
            for j in 0..N {
                eta[j] = eta[j] + rk[j] * zk;
            }
        }
        if !eta.iter().all(|&e| within(e)) {
            self.fault = true;
            return;
        }
        let mut pe = [F::ZERO; N];
        let mut pp = [F::ZERO; N];
        let mut ok = true;
        for i in 0..N {
            let mut a = F::ZERO;
            let mut b = F::ZERO;
            for j in 0..N {
                a = a + p[i][j] * eta[j];
                b = b + p[i][j] * phi[j];
            }
            pe[i] = a;
            pp[i] = b;
            ok &= within(a) & within(b);
        }
        if !ok {
            self.fault = true;
            return;
        }
        let (mut s11, mut s12, mut s21, mut s22) = (F::ZERO, F::ZERO, F::ZERO, F::ZERO);
        for i in 0..N {
            s11 = s11 + eta[i] * pe[i];
            s12 = s12 + eta[i] * pp[i];
            s21 = s21 + phi[i] * pe[i];
            s22 = s22 + phi[i] * pp[i];
        }
        s11 = s11 - zz;
        s12 = s12 + F::ONE;
        s21 = s21 + F::ONE;
        if !(within(s11) & within(s12) & within(s21) & within(s22)) {
            self.fault = true;
            return;
        }
        let det = s11 * s22 - s12 * s21;
        // S^-1 = adj(S) / det stays within GUARD when every |S_ij| <= GUARD min(|det|, 1).
        let mut scale = det.abs();
        if scale > F::ONE {
            scale = F::ONE;
        }
        let lim = g * scale;
        if det == F::ZERO
            || !(s11.abs() <= lim && s12.abs() <= lim && s21.abs() <= lim && s22.abs() <= lim)
        {
            self.fault = true;
            return;
        }
        let i11 = s22 / det;
        let i12 = -s12 / det;
        let i21 = -s21 / det;
        let i22 = s11 / det;
        let mut k0 = [F::ZERO; N];
        let mut k1 = [F::ZERO; N];
        for i in 0..N {
            k0[i] = pe[i] * i11 + pp[i] * i21;
            k1[i] = pe[i] * i12 + pp[i] * i22;
            ok &= within(k0[i]) & within(k1[i]);
        }
        let mut et = F::ZERO;
        let mut ft = F::ZERO;
        for j in 0..N {
            et = et + eta[j] * theta[j];
            ft = ft + phi[j] * theta[j];
        }
        let r0 = zr - et;
        let r1 = y - ft;
        if !(ok & within(r0) & within(r1)) {
            self.fault = true;
            return;
        }
        for i in 0..N {
            theta[i] = theta[i] + (k0[i] * r0 + k1[i] * r1);
            ok &= within(theta[i]);
        }
        let mut ep = [F::ZERO; N];
        let mut fp = [F::ZERO; N];
        for j in 0..N {
            let mut a = F::ZERO;
            let mut b = F::ZERO;
            for i in 0..N {
                a = a + eta[i] * p[i][j];
                b = b + phi[i] * p[i][j];
            }
            ep[j] = a;
            fp[j] = b;
            ok &= within(a) & within(b);
        }
        if !ok {
            self.fault = true;
            return;
        }
        for i in 0..N {
            for j in 0..N {
                let v = p[i][j] - (k0[i] * ep[j] + k1[i] * fp[j]);
                p[i][j] = v;
                ok &= within(v);
            }
        }
        if !ok {
            self.fault = true;
            return;
        }
        // R and rho need no check: |y| <= 2^D SAMPLE_LIMIT keeps them within GUARD.
        for ((&hz, rk), rhok) in zh.iter().zip(r.iter_mut()).zip(rho.iter_mut()) {
            let zk = -hz;
            for j in 0..N {
                rk[j] = rk[j] + zk * phi[j];
            }
            *rhok = *rhok + zk * y;
        }
        self.updates += 1;
    }
}

impl<F: Real> Dump for Oriv<F> {
    fn dump(&self, prefix: &str, out: &mut Vec<(String, u64)>) {
        let n = self.n;
        for (i, t) in self.theta.iter().enumerate() {
            out.push((format!("{prefix}Theta[{i}]"), t.bits()));
        }
        out.push((format!("{prefix}Updates"), self.updates as u64));
        out.push((format!("{prefix}Fault"), self.fault as u64));
        for (i, v) in self.history.words().iter().enumerate() {
            out.push((format!("{prefix}History[{i}]"), v.bits()));
        }
        out.push((format!("{prefix}Run"), self.run as i64 as u64));
        for (idx, v) in self.p.iter().enumerate() {
            out.push((format!("{prefix}Cov[{},{}]", idx / n, idx % n), v.bits()));
        }
        for (idx, v) in self.r.iter().enumerate() {
            out.push((format!("{prefix}Rzphi[{},{}]", idx / n, idx % n), v.bits()));
        }
        for (i, v) in self.rho.iter().enumerate() {
            out.push((format!("{prefix}Rzy[{i}]"), v.bits()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::GenArgs;

    /// The AVX and the baseline build of the update leave the same state bits after every call:
    /// every n, q 6 and 16, LREAL and REAL, through updates, restarts, invalid differences and
    /// numerical faults (a burst of large differences). The AVX one is what every other test
    /// compares with the ST and the C on this machine.
    #[test]
    fn avx_and_baseline_updates_are_the_same() {
        assert!(
            Avx::detect().is_some() || !cfg!(target_arch = "x86_64"),
            "this x86_64 CPU has no AVX: the AVX update cannot be compared"
        );
        for n in 1..=8 {
            for q in [6, 16] {
                let args = GenArgs {
                    order: Some(n),
                    q: Some(q.max(n)),
                    ..Default::default()
                };
                let plan = Plan::new(&args.resolve().unwrap());
                same_bits::<f64>(&plan);
                same_bits::<f32>(&plan);
            }
        }
    }

    fn same_bits<F: Real>(plan: &Plan) {
        let mut avx = Oriv::<F>::new(plan);
        let mut base = Oriv::<F>::new(plan);
        base.avx = None;
        let (mut faults, mut updates) = (0, 0);
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        for t in 0..3000u32 {
            // Uniform noise from a small LCG, with a burst of large values.
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let noise = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let burst = if (1000..1040).contains(&(t % 1500)) {
                1e30
            } else {
                1.0
            };
            let y = F::from_f64(noise * burst * 1e-3);
            let (restart, valid) = (t % 500 == 0, t % 377 != 5);
            avx.step(restart, y, valid);
            base.step(restart, y, valid);
            let (mut a, mut b) = (Vec::new(), Vec::new());
            avx.dump("", &mut a);
            base.dump("", &mut b);
            assert_eq!(a, b, "n {}, m {}, call {t}", plan.n, plan.m);
            faults += avx.fault as u32;
            updates += avx.updates;
        }
        assert!(updates > 0, "updates ran");
        assert!(faults > 0, "the burst made a numerical fault");
    }
}
