//! The JSON of `check --json`.

use super::{CheckReport, SafetyCheck};
use formctl_sim::testbed::TestbedFit;
use formctl_sim::variants::Barrier;
use serde_json::{Value, json};

impl SafetyCheck {
    fn to_json(&self) -> Value {
        let s = &self.safety;
        json!({
            "barrier": s.barrier.name(),
            "safety_radius": num(s.safety_radius),
            "radius": num(self.radius),
            "barrier_gain": num(s.gain),
            "magnitude_limit": num(s.magnitude_limit),
            "arena": s.arena.map(|a| [a.x_min, a.x_max, a.y_min, a.y_max]),
            "sensing_radius": match s.barrier { Barrier::Local { sensing_radius } => num(sensing_radius), Barrier::Centralized => Value::Null },
            "formation_closest_pair": self.formation_closest.map(|(d, i, j)| json!({"distance": num(d), "agents": [i, j]})),
        })
    }
}

fn testbed_json(fit: &TestbedFit) -> Value {
    json!({
        "profile": fit.testbed.profile.name(),
        "fits": fit.fits(),
        "robots": fit.robots,
        "max_robots": formctl_core::Testbed::MAX_ROBOTS,
        "starts_outside": fit.starts_outside,
        "starts_too_close": fit.starts_too_close.iter().map(|(i, j)| [i, j]).collect::<Vec<_>>(),
        "starts_within_barrier": fit.starts_within_barrier.iter().map(|(i, j)| [i, j]).collect::<Vec<_>>(),
        "iterations": fit.iterations,
        "path_margin": num(fit.path_margin),
        "turn_rate_needed": num(fit.turn_rate_needed),
        "turn_rate_allowed": num(fit.turn_rate_allowed),
        "barrier_guarantees_collision_test": fit.barrier_guarantees(),
        "barrier_radius_needed": num(fit.barrier_radius_needed),
    })
}

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

impl CheckReport {
    /// The JSON of `check --json`, with exactly the documented keys.
    pub fn to_json(&self) -> Value {
        let spanning_tree = self.spanning_tree.as_ref().map(|st| {
            json!({
                "exists": st.exists,
                "roots": st.roots.iter().map(|r| r + 1).collect::<Vec<_>>(),
                "unreachable": st.best_root.as_ref().map(|(_, u)| u.iter().map(|k| k + 1).collect::<Vec<_>>()).unwrap_or_default(),
            })
        });
        let bounds = self.bounds.as_ref().map(|b| {
            json!({
                "c": num(b.c),
                "c_min": num(b.c_min),
                "c_satisfied": b.c_satisfied,
                "M": num(b.m),
                "h_max_paper": num(b.h_max),
                "period": self.period.map(num),
                "period_within_h_max": self.period.map(|h| b.period_within_h_max(h)),
                "rotation_rate": num(b.rotation_rate),
                "direction": b.direction.map(|d| d.as_str()),
            })
        });
        let analysis = self.name.as_ref().map(|_| {
            json!({
                "stability_boundary": self.stability_boundary.map(num),
                "stability_boundary_skipped": self.boundary_skipped,
                "variant_boundary": self.variant_boundary.as_ref().map(|(label, h)| json!({"law": label, "h": num(*h)})),
                "settled_radius_offset_max": self.equilibrium.as_ref().map(|eq| if self.compensated { json!(0.0) } else { num(eq.radial_offset.iter().cloned().fold(0.0, f64::max)) }),
                "engine": self.engine.as_ref().map(|(name, _)| name.clone()),
                "robot": self.robot,
                "fast_engine_not_covering": self.engine.as_ref().and_then(|(_, why)| why.clone()),
                "winding_consistent": self.winding.as_ref().map(|w| w.consistent),
                "modes": self.modes.as_ref().map(|m| m.iter().map(|t| json!({
                    "angle_error": t.angle_error.name(),
                    "reaches_formation": t.reaches_formation,
                    "spacing_error_max": num(t.spacing_error_max),
                    "diverged": t.diverged,
                })).collect::<Vec<_>>()),
                "modes_skipped": self.modes_skipped,
                "stiffness": self.stiffness.map(|st| json!({"rate": num(st.rate), "steps_estimate": num(st.steps_estimate)})),
                "safety": self.safety.as_ref().map(SafetyCheck::to_json),
                "testbed": self.testbed.as_ref().map(testbed_json),
            })
        });
        json!({
            "ok": self.ok(),
            "errors": self.errors.iter().map(|e| json!({"field": e.field, "message": e.message})).collect::<Vec<_>>(),
            "warnings": self.warnings,
            "admissible": self.admissible,
            "spanning_tree": spanning_tree,
            "bounds": bounds,
            "analysis": analysis,
        })
    }
}
