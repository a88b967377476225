//! Measurement noise for the reference engines (see [`crate::variants::Noise`]).

use super::closed_loop::{Draws, Perturbation};
use crate::variants::Noise;
use formctl_core::Vec2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Every agent's stream and current draws.
#[derive(Debug, Clone)]
pub(crate) struct Sensors {
    spec: Noise,
    offsets: Vec<usize>,
    rngs: Vec<ChaCha8Rng>,
    target: Vec<Perturbation>,
    edges: Vec<Perturbation>,
    velocity: Vec<Vec2>,
}

const EXACT: Perturbation = Perturbation {
    cos: 1.0,
    sin: 0.0,
    scale: 1.0,
};

impl Sensors {
    /// The streams of `agents` agents whose edges are `offsets` (CSR);
    /// nothing drawn yet (every measurement exact until the first draw).
    pub fn new(spec: Noise, offsets: &[usize]) -> Self {
        let agents = offsets.len() - 1;
        let rngs = (0..agents)
            .map(|i| {
                let mut r = ChaCha8Rng::seed_from_u64(spec.seed);
                r.set_stream(i as u64);
                r
            })
            .collect();
        Sensors {
            spec,
            offsets: offsets.to_vec(),
            rngs,
            target: vec![EXACT; agents],
            edges: vec![EXACT; offsets[agents]],
            velocity: vec![Vec2::ZERO; agents],
        }
    }

    fn perturbation(rng: &mut ChaCha8Rng, bearing: f64, range: f64) -> Perturbation {
        let b: f64 = rng.sample(StandardNormal);
        let r: f64 = rng.sample(StandardNormal);
        let angle = bearing * b;
        Perturbation {
            cos: libm::cos(angle),
            sin: libm::sin(angle),
            scale: 1.0 + range * r,
        }
    }

    /// New draws for agent i, in the documented order: the target's
    /// (bearing, range), each edge's, then the velocity's (x, y).
    pub fn draw(&mut self, i: usize) {
        let (b, r, v) = (
            self.spec.bearing,
            self.spec.range,
            self.spec.target_velocity,
        );
        let rng = &mut self.rngs[i];
        self.target[i] = Self::perturbation(rng, b, r);
        for k in self.offsets[i]..self.offsets[i + 1] {
            self.edges[k] = Self::perturbation(rng, b, r);
        }
        let x: f64 = rng.sample(StandardNormal);
        let y: f64 = rng.sample(StandardNormal);
        self.velocity[i] = Vec2::new(v * x, v * y);
    }

    /// New draws for every agent.
    pub fn draw_all(&mut self) {
        for i in 0..self.rngs.len() {
            self.draw(i);
        }
    }

    /// Agent i's current draws.
    pub fn of(&self, i: usize) -> Draws<'_> {
        let first = self.offsets[i];
        Draws {
            target: self.target[i],
            first_edge: first,
            edges: &self.edges[first..self.offsets[i + 1]],
            velocity: self.velocity[i],
        }
    }
}
