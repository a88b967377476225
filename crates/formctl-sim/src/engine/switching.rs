//! Where the law switches branch, for the continuous engines.
//!
//! With `controller.angle_error = "wrapped"` or `"shortest"` the spacing
//! error `e_ij` jumps by `2 pi` where a measured angle crosses 0 (wrapped)
//! or the error crosses a half turn (shortest): the right-hand side is
//! discontinuous there. Integrating across such a jump would spoil the
//! step's error estimate and its accuracy, so the engines integrate the
//! smooth law of one branch and locate the switch:
//!
//! * every edge holds its branch `m_k` (a whole number of turns, see
//!   [`AngleError::branch`]), and the right-hand side uses
//!   `e_k = alphahat_k - d_k - 2 pi m_k`, smooth in the state;
//! * after every accepted step the branch at the step's end is compared
//!   with the held one; where it differs, the crossing is located on the
//!   dense output by bisection (to a relative `1e-13` of the step), the step
//!   is truncated there, the branch switched, and the integrator restarts;
//! * at each switch the flow is checked on both sides: if it pushes back
//!   towards the surface from the new side too, the solution slides along
//!   it (chattering). The first such switch is reported
//!   (`metrics.json`'s `chattering`); an edge that keeps switching back
//!   within a vanishing time is then no longer located but re-read at the
//!   end of every step, so the run finishes — on a regularised solution,
//!   no longer exact past that time. (For the paper's single-integrator law
//!   sliding cannot happen: crossing a jump of `e_ij` by `2 pi` changes
//!   `d/dt alphahat_ij` by `-lambda mu^2 a_ij (tanh(e+) - tanh(e-))`, always
//!   in the direction of the crossing, so the flow pushes through; it can
//!   with saturation or unicycles, on the reference engine.)
//!
//! `alphahat_k` is `theta_j - theta_i + 2 pi n_k` from the state's
//! unwrapped angles (exact, see the engines).

use super::integrator::{Dense, OdeSystem};
use crate::variants::AngleError;
use formctl_core::TWO_PI;
use std::cell::RefCell;

/// An edge's angle in the state: `y[theta + j] - y[theta + i] + offset`.
#[derive(Debug, Clone)]
pub(crate) struct EdgeAngles {
    /// Index of `theta_1` in the state vector.
    pub theta: usize,
    /// Measuring agent of each edge.
    pub src: Vec<usize>,
    /// Measured agent of each edge.
    pub dst: Vec<usize>,
    /// `2 pi n_k`.
    pub offset: Vec<f64>,
}

impl EdgeAngles {
    #[inline]
    pub fn alphahat(&self, y: &[f64], k: usize) -> f64 {
        y[self.theta + self.dst[k]] - y[self.theta + self.src[k]] + self.offset[k]
    }
}

/// The first switch at which the flow slid along the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chattering {
    /// When (s).
    pub t: f64,
    /// The edge (index in the topology's edge order).
    pub edge: usize,
}

/// The held branches and the switch logic. Shared by reference between the
/// right-hand side (which reads `bias`) and the step sink (which switches
/// branches between evaluations), so its state sits in `RefCell`s.
#[derive(Debug)]
pub(crate) struct Switching {
    mode: AngleError,
    spacing: Vec<f64>,
    /// `e_k = alphahat_k - bias_k` with `bias_k = d_k + 2 pi m_k`: what the
    /// right-hand side reads.
    pub bias: RefCell<Vec<f64>>,
    /// Bumped at every change of `bias`, so readers can cache what they
    /// derive from it.
    pub version: std::cell::Cell<u64>,
    state: RefCell<State>,
}

#[derive(Debug)]
struct State {
    held: Vec<f64>,
    /// Edges no longer located (they chatter).
    unlocated: Vec<bool>,
    last_switch: Vec<f64>,
    quick_returns: Vec<u32>,
    /// The first sliding switch.
    pub chattering: Option<Chattering>,
    /// Switches located so far.
    pub switches: u64,
    zeno_window: f64,
    candidates: Vec<usize>,
    probe: Vec<f64>,
}

impl Switching {
    /// Branches held at their values in state `y0`.
    pub fn new(
        mode: AngleError,
        spacing: &[f64],
        angles: &EdgeAngles,
        y0: &[f64],
        duration: f64,
    ) -> Self {
        let held: Vec<f64> = (0..spacing.len())
            .map(|k| mode.branch(angles.alphahat(y0, k), spacing[k]))
            .collect();
        let bias = held
            .iter()
            .zip(spacing)
            .map(|(m, d)| d + TWO_PI * m)
            .collect();
        Switching {
            mode,
            spacing: spacing.to_vec(),
            bias: RefCell::new(bias),
            version: std::cell::Cell::new(0),
            state: RefCell::new(State {
                held,
                unlocated: vec![false; spacing.len()],
                last_switch: vec![f64::NEG_INFINITY; spacing.len()],
                quick_returns: vec![0; spacing.len()],
                chattering: None,
                switches: 0,
                zeno_window: 1e-9 * duration.max(1.0),
                candidates: Vec::new(),
                probe: vec![0.0; y0.len()],
            }),
        }
    }

    /// The first sliding switch, if any.
    pub fn chattering(&self) -> Option<Chattering> {
        self.state.borrow().chattering
    }

    /// How many switches were located.
    pub fn switches(&self) -> u64 {
        self.state.borrow().switches
    }

    /// Whether the mode has branches at all (the paper's has none).
    pub fn active(&self) -> bool {
        !self.mode.is_continuous()
    }

    fn set(&self, st: &mut State, k: usize, m: f64) {
        st.held[k] = m;
        self.bias.borrow_mut()[k] = self.spacing[k] + TWO_PI * m;
        self.version.set(self.version.get() + 1);
    }

    /// After an accepted step `[t0, t1]` ending in `y1`: `None` when no
    /// located branch changed, otherwise the time to truncate the step at
    /// (the branches of the edges crossing there are switched, and the
    /// flow there is checked for sliding with `system`).
    pub fn after_step(
        &self,
        t0: f64,
        t1: f64,
        y1: &[f64],
        dense: &mut dyn Dense,
        angles: &EdgeAngles,
        system: &dyn OdeSystem,
    ) -> Option<f64> {
        if !self.active() {
            return None;
        }
        let mut guard = self.state.borrow_mut();
        let st = &mut *guard;
        st.candidates.clear();
        for k in 0..st.held.len() {
            let m = self.mode.branch(angles.alphahat(y1, k), self.spacing[k]);
            if m != st.held[k] {
                if st.unlocated[k] {
                    self.set(st, k, m);
                } else {
                    st.candidates.push(k);
                }
            }
        }
        if st.candidates.is_empty() {
            return None;
        }
        // The earliest crossing among the candidates, by bisection on the
        // dense output of the two angles involved.
        let mut first = (t1, usize::MAX);
        // To a relative 1e-13 of the step, and never below what the time
        // variable resolves (bisection stops when the midpoint rounds onto
        // an end).
        let tol = (1e-13 * (t1 - t0)).max(4.0 * f64::EPSILON * t1.abs());
        let candidates = std::mem::take(&mut st.candidates);
        for &k in &candidates {
            let held = st.held[k];
            let (mut lo, mut hi) = (t0, t1.min(first.0));
            if hi < t1 {
                // Only a crossing before the earliest so far matters.
                let m = self.mode.branch(
                    angle_at(dense, angles, k, hi, &mut st.probe),
                    self.spacing[k],
                );
                if m == held {
                    continue;
                }
            }
            for _ in 0..200 {
                if hi - lo <= tol {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let m = self.mode.branch(
                    angle_at(dense, angles, k, mid, &mut st.probe),
                    self.spacing[k],
                );
                if m == held {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if hi < first.0 || (hi == first.0 && k < first.1) {
                first = (hi, k);
            }
        }
        st.candidates = candidates;
        let (t_switch, _) = first;
        // Switch every candidate that has crossed by t_switch.
        let mut probe = std::mem::take(&mut st.probe);
        dense.at(t_switch, &mut probe);
        let mut switched = Vec::new();
        for &k in &st.candidates {
            let m = self
                .mode
                .branch(angles.alphahat(&probe, k), self.spacing[k]);
            if m != st.held[k] {
                switched.push((k, st.held[k], m));
            }
        }
        if switched.is_empty() {
            st.probe = probe;
            return None;
        }
        // Sliding: the rate of alphahat_k on the new side points back.
        let mut before = vec![0.0; probe.len()];
        let mut after = vec![0.0; probe.len()];
        system.rhs(t_switch, &probe, &mut before);
        for &(k, _, m) in &switched {
            self.set(st, k, m);
        }
        system.rhs(t_switch, &probe, &mut after);
        for &(k, old, new) in &switched {
            let rate =
                |dy: &[f64]| dy[angles.theta + angles.dst[k]] - dy[angles.theta + angles.src[k]];
            let direction = (new - old).signum();
            let pushes_back = rate(&after) * direction < 0.0 && rate(&before) * direction > 0.0;
            if pushes_back && st.chattering.is_none() {
                st.chattering = Some(Chattering {
                    t: t_switch,
                    edge: k,
                });
            }
            if t_switch - st.last_switch[k] < st.zeno_window {
                st.quick_returns[k] += 1;
                if st.quick_returns[k] >= 8 {
                    st.unlocated[k] = true;
                    if st.chattering.is_none() {
                        st.chattering = Some(Chattering {
                            t: t_switch,
                            edge: k,
                        });
                    }
                }
            } else {
                st.quick_returns[k] = 0;
            }
            st.last_switch[k] = t_switch;
            st.switches += 1;
        }
        st.probe = probe;
        Some(t_switch)
    }
}

fn angle_at(
    dense: &mut dyn Dense,
    angles: &EdgeAngles,
    k: usize,
    t: f64,
    probe: &mut [f64],
) -> f64 {
    let i = dense.component(t, angles.theta + angles.src[k], probe);
    let j = dense.component(t, angles.theta + angles.dst[k], probe);
    j - i + angles.offset[k]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::dopri5::DormandPrinceInPlace;
    use crate::engine::integrator::{Integrator, StepSink, StepVerdict};
    use std::ops::ControlFlow;

    /// Two angles, one edge "0 measures 1", the wrapped error with d = 0,
    /// and a flow that pushes the error towards the nearer end of its
    /// branch's window `[0, 2pi)`: it reaches 0 and, on the other branch,
    /// is pushed straight back: a sliding mode, which must be reported
    /// (and must not stall the integration).
    struct Toy<'a> {
        switching: &'a Switching,
    }

    impl OdeSystem for Toy<'_> {
        fn dimension(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            let e = y[1] - y[0] - self.switching.bias.borrow()[0];
            dy[0] = 0.0;
            dy[1] = if e < PI_ { -1.0 } else { 1.0 };
        }
    }

    const PI_: f64 = core::f64::consts::PI;

    struct Sink<'a> {
        switching: &'a Switching,
        angles: &'a EdgeAngles,
        system: &'a Toy<'a>,
        max_dev_after: f64,
    }

    impl StepSink for Sink<'_> {
        fn output(&mut self, _t: f64, _y: &[f64]) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn step(&mut self, t0: f64, t1: f64, y1: &[f64], dense: &mut dyn Dense) -> StepVerdict {
            if t1 > 0.6 {
                self.max_dev_after = self.max_dev_after.max((y1[1] - y1[0]).abs());
            }
            match self
                .switching
                .after_step(t0, t1, y1, dense, self.angles, self.system)
            {
                Some(t) => StepVerdict::Truncate(t),
                None => StepVerdict::Continue,
            }
        }
    }

    #[test]
    fn a_sliding_switch_is_reported_and_does_not_stall() {
        let angles = EdgeAngles {
            theta: 0,
            src: vec![0],
            dst: vec![1],
            offset: vec![0.0],
        };
        let y0 = [0.0, 0.5];
        let switching = Switching::new(AngleError::Wrapped, &[0.0], &angles, &y0, 2.0);
        let system = Toy {
            switching: &switching,
        };
        let mut sink = Sink {
            switching: &switching,
            angles: &angles,
            system: &system,
            max_dev_after: 0.0,
        };
        let mut dp = DormandPrinceInPlace::new(1e-9, 1e-12);
        let end = dp
            .integrate(&system, 0.0, &y0, 2.0, &[], &mut sink)
            .unwrap();
        assert_eq!(end.t, 2.0, "the integration finishes");
        let c = switching
            .chattering()
            .expect("the sliding switch is reported");
        assert!((c.t - 0.5).abs() < 1e-9, "at t = {}", c.t);
        assert_eq!(c.edge, 0);
        // Past the report the edge is no longer located but re-read at every
        // step's end: the run finishes, on a regularised (not exact)
        // solution that stays within a step's motion of the surface.
        assert!(sink.max_dev_after.is_finite() && sink.max_dev_after < 2.0);
        assert!(
            switching.switches() >= 8,
            "{} switches",
            switching.switches()
        );
    }

    #[test]
    fn a_crossing_that_pushes_through_is_not_sliding() {
        // The flow drives the angle down through 0 on both sides.
        struct Down;
        impl OdeSystem for Down {
            fn dimension(&self) -> usize {
                2
            }
            fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = 0.0;
                dy[1] = -1.0;
            }
        }
        let angles = EdgeAngles {
            theta: 0,
            src: vec![0],
            dst: vec![1],
            offset: vec![0.0],
        };
        let y0 = [0.0, 0.5];
        let switching = Switching::new(AngleError::Wrapped, &[0.0], &angles, &y0, 2.0);
        struct S<'a>(&'a Switching, &'a EdgeAngles);
        impl StepSink for S<'_> {
            fn output(&mut self, _t: f64, _y: &[f64]) -> ControlFlow<()> {
                ControlFlow::Continue(())
            }
            fn step(&mut self, t0: f64, t1: f64, y1: &[f64], dense: &mut dyn Dense) -> StepVerdict {
                match self.0.after_step(t0, t1, y1, dense, self.1, &Down) {
                    Some(t) => StepVerdict::Truncate(t),
                    None => StepVerdict::Continue,
                }
            }
        }
        let mut dp = DormandPrinceInPlace::new(1e-9, 1e-12);
        dp.integrate(&Down, 0.0, &y0, 2.0, &[], &mut S(&switching, &angles))
            .unwrap();
        assert_eq!(switching.switches(), 1);
        assert!(switching.chattering().is_none());
    }
}
