//! `[controller]`: the gains `lambda, gamma, mu, c` of the law (Eq. 4) and
//! its variant keys (angle error, hold compensation, speed cap).

use formctl_core::Gains;
use formctl_sim::variants::{AngleError, LawVariant};

use super::Errs;
use crate::scenario::raw::RawController;

/// The law's variant keys of `[controller]`.
pub(super) fn law_variant(e: &mut Errs, raw: Option<&RawController>) -> Option<LawVariant> {
    let mut v = LawVariant::default();
    let Some(c) = raw else {
        return Some(v);
    };
    let mut ok = true;
    if let Some(name) = &c.angle_error {
        match AngleError::from_name(name) {
            Some(m) => v.angle_error = m,
            None => {
                let known: Vec<&str> = AngleError::ALL.iter().map(|(_, n)| *n).collect();
                e.push(
                    "controller.angle_error",
                    format!(
                        "unknown angle error `{name}`: known are {}",
                        known.join(", ")
                    ),
                );
                ok = false;
            }
        }
    }
    v.compensate_hold = c.compensate_hold.unwrap_or(false);
    if let Some(m) = c.max_speed {
        match e.positive("controller.max_speed", m) {
            Some(m) => v.max_speed = Some(m),
            None => ok = false,
        }
    }
    ok.then_some(v)
}

/// The gains of `[controller]`, each required and checked (`mu` non-zero).
pub(super) fn controller(e: &mut Errs, raw: Option<&RawController>) -> Option<Gains> {
    let Some(c) = raw else {
        e.push(
            "controller",
            "missing table [controller] with lambda, gamma, mu and c",
        );
        return None;
    };
    let lambda = e.required(
        "controller.lambda",
        c.lambda,
        "the overall gain lambda (> 0; the paper uses 0.5)",
    );
    let gamma = e.required(
        "controller.gamma",
        c.gamma,
        "the radial gain gamma (> 0; the paper uses 1)",
    );
    let mu = e.required(
        "controller.mu",
        c.mu,
        "the angular gain mu (non-zero, its sign the direction; the paper uses -1)",
    );
    let cc = e.required(
        "controller.c",
        c.c,
        "the constant c of f_i (Theorem 1 wants c > |mu| max_i sum_j a_ij; the paper uses 1.1)",
    );
    let lambda = lambda.and_then(|v| e.positive("controller.lambda", v));
    let gamma = gamma.and_then(|v| e.positive("controller.gamma", v));
    let mu = mu.and_then(|v| e.finite("controller.mu", v)).and_then(|v| {
        if v == 0.0 {
            e.push("controller.mu", "must be non-zero: mu = 0 switches the angular motion and the spacing consensus off (its sign sets the direction of rotation)");
            None
        } else {
            Some(v)
        }
    });
    let cc = cc.and_then(|v| e.finite("controller.c", v));
    let gains = Gains::new(lambda?, gamma?, mu?, cc?);
    match gains {
        Ok(g) => Some(g),
        Err(err) => {
            e.push("controller", err.to_string());
            None
        }
    }
}
