//! Key validation, key times and the distribution of optimisation nodes (thesis 4.2.5, 5.3).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::error::{Error, ErrorKind, Result};
use crate::kinematics::pose::dist2_vec12;
use crate::kinematics::{Body, Pose};
use crate::optimize::EnergyKind;

/// Quaternions whose norm differs from 1 by more than this are rejected.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// Largest magnitude accepted for key translations, mesh vertices and sample points: squares
/// and fifth powers (mass integrals) of larger values would overflow.
pub const MAX_COORDINATE: f64 = 1e15;

/// Shortest key interval, relative to the whole motion's duration.
pub const MIN_RELATIVE_INTERVAL: f64 = 1e-12;

/// Largest number of output poses a solve accepts.
pub const MAX_SAMPLE_COUNT: usize = 4_000_000;

/// Default number of node steps per key interval.
pub const DEFAULT_STEPS_PER_INTERVAL: usize = 50;

/// A validated key pose: the user's normalised quaternion and translation, and the same pose
/// in the principal frame.
#[derive(Debug, Clone, Copy)]
pub struct Key {
    /// Unit quaternion body → world as given (normalised).
    pub quaternion: UnitQuaternion<f64>,
    /// Translation as given.
    pub translation: Vector3<f64>,
    /// In the principal frame.
    pub pose: Pose,
}

/// Validates and converts key poses (`quaternions` w-first).
pub fn validate_keys(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
) -> Result<Vec<Key>> {
    validate_poses(body, quaternions, translations, "key")
}

/// [`validate_keys`] with `noun` ("key", "pose") in the messages.
pub fn validate_poses(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    noun: &str,
) -> Result<Vec<Key>> {
    if quaternions.len() != translations.len() {
        return Err(Error::invalid(format!(
            "{} quaternions but {} translations",
            quaternions.len(),
            translations.len()
        )));
    }
    if quaternions.len() < 2 {
        return Err(Error::invalid(format!(
            "{noun}_count = {}: a motion needs at least 2 {noun} poses",
            quaternions.len()
        )));
    }
    let mut keys = Vec::with_capacity(quaternions.len());
    for (i, (q, t)) in quaternions.iter().zip(translations).enumerate() {
        if !q.iter().chain(t.iter()).all(|v| v.is_finite()) {
            return Err(Error::invalid(format!(
                "{noun} {i}: pose has a non-finite value (rotation {q:?}, translation {t:?})"
            )));
        }
        if let Some(c) = t.iter().find(|c| c.abs() > MAX_COORDINATE) {
            return Err(Error::invalid(format!(
                "key {i}: translation component {c:e} exceeds the limit of {MAX_COORDINATE:e}"
            )));
        }
        let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(Error::invalid(format!(
                "{noun} {i}: quaternion ({}, {}, {}, {}) has norm {norm}, not 1 within {:e}",
                q[0], q[1], q[2], q[3], QUATERNION_NORM_TOLERANCE
            )));
        }
        let quaternion = UnitQuaternion::new_unchecked(Quaternion::new(
            q[0] / norm,
            q[1] / norm,
            q[2] / norm,
            q[3] / norm,
        ));
        let translation = Vector3::from(*t);
        keys.push(Key {
            quaternion,
            translation,
            pose: Pose::from_user(body, &quaternion, &translation),
        });
    }
    Ok(keys)
}

/// Distances of consecutive keys in the body metric (cyclic: including the closing pair).
pub fn key_chords(body: &Body, keys: &[Key], cyclic: bool) -> Vec<f64> {
    let w = body.weights();
    let n = keys.len();
    let intervals = if cyclic { n } else { n - 1 };
    (0..intervals)
        .map(|i| {
            let a = keys[i].pose.to_vec12();
            let b = keys[(i + 1) % n].pose.to_vec12();
            dist2_vec12(&a, &b, &w).sqrt()
        })
        .collect()
}

/// Key times: validated user times, or chord length in the metric starting at 0.
pub fn key_times(
    body: &Body,
    keys: &[Key],
    times: Option<&[f64]>,
    cyclic: bool,
) -> Result<Vec<f64>> {
    let n = keys.len();
    let expected = if cyclic { n + 1 } else { n };
    match times {
        Some(t) => {
            if t.len() != expected {
                return Err(Error::invalid(format!(
                    "{} key times given for {n} keys; {} motions take {expected} \
                     (cyclic: one more, when the motion is back at key 0)",
                    t.len(),
                    if cyclic { "cyclic" } else { "open" }
                )));
            }
            for (i, &ti) in t.iter().enumerate() {
                if !ti.is_finite() {
                    return Err(Error::invalid(format!(
                        "key_times[{i}] = {ti} is not finite",
                        ti = crate::error::num(ti)
                    )));
                }
                if i > 0 && !(ti > t[i - 1]) {
                    return Err(Error::invalid(format!(
                        "key_times must increase strictly: key_times[{}] = {} but key_times[{i}] = {ti}",
                        i - 1,
                        t[i - 1],
                        ti = crate::error::num(ti)
                    )));
                }
            }
            Ok(t.to_vec())
        }
        None => {
            let chords = key_chords(body, keys, cyclic);
            let scale = chords.iter().fold(0.0f64, |a, &b| a.max(b));
            let radius = body.mass_properties().bounding_radius;
            let mut out = Vec::with_capacity(expected);
            out.push(0.0);
            for (i, &c) in chords.iter().enumerate() {
                if !(c > 1e-12 * scale.max(radius)) {
                    return Err(Error::invalid(format!(
                        "keys {i} and {} are the same pose: with key_times = NULL the time of a \
                         key interval is its length, so give times to hold a pose",
                        (i + 1) % n
                    )));
                }
                out.push(out[i] + c);
            }
            Ok(out)
        }
    }
}

/// Maps key times to unit time: returns `(t0, span, (t − t0) / span)`, rejecting a span that
/// is not a positive finite duration and key intervals shorter than
/// [`MIN_RELATIVE_INTERVAL`] of it.
pub fn unit_times(times: &[f64]) -> Result<(f64, f64, Vec<f64>)> {
    let t0 = times[0];
    let span = times[times.len() - 1] - t0;
    if !(span > 0.0) || !span.is_finite() {
        return Err(Error::invalid(format!(
            "the key times span {span}, which is not a positive finite duration",
            span = crate::error::num(span)
        )));
    }
    let unit: Vec<f64> = times.iter().map(|t| (t - t0) / span).collect();
    for (i, w) in unit.windows(2).enumerate() {
        if !(w[1] - w[0] >= MIN_RELATIVE_INTERVAL) {
            return Err(Error::invalid(format!(
                "key interval {i} lasts {:e} of the whole motion; intervals shorter than \
                 {MIN_RELATIVE_INTERVAL:e} of it cannot be resolved",
                w[1] - w[0]
            )));
        }
    }
    Ok((t0, span, unit))
}

/// The node times of `lay` in the caller's time unit, `t0 + span·u`, with the keys (and a
/// cyclic layout's period end, which stays appended) exactly at `user_times`. Errors
/// ([`ErrorKind::InvalidArgument`]) when they do not increase strictly: the poses of a key
/// interval lie closer together than doubles resolve at the magnitude of its times (key times
/// stamped in epoch seconds a few microseconds apart, or adjacent doubles).
pub fn user_node_times(
    lay: &NodeLayout,
    user_times: &[f64],
    t0: f64,
    span: f64,
    cyclic: bool,
) -> Result<Vec<f64>> {
    let mut out: Vec<f64> = lay.times.iter().map(|u| t0 + span * u).collect();
    for (k, &kn) in lay.key_nodes.iter().enumerate() {
        out[kn] = user_times[k];
    }
    if cyclic {
        let n = lay.count;
        out[n] = user_times[user_times.len() - 1];
    }
    if let Some(j) = out.windows(2).position(|w| !(w[1] > w[0])) {
        let i = lay.interval[j.min(lay.interval.len() - 1)];
        let (a, b) = (user_times[i], user_times[i + 1]);
        let poses = (0..lay.count)
            .filter(|&j| lay.interval[j] == i && !lay.key_nodes.contains(&j))
            .count();
        let m = a.abs().max(b.abs());
        let ulp = f64::from_bits(m.to_bits() + 1) - m;
        return Err(Error::invalid(format!(
            "key interval {i} (key_times {a:e} to {b:e}) cannot hold its {poses} interior \
             poses at distinct times: near {m:e} doubles are {ulp:e} apart; give fewer poses, \
             or times relative to the first key"
        )));
    }
    Ok(out)
}

/// Most node steps per key interval whose discrete system `energy`'s optimiser solves
/// reliably in double precision. The system of a chain of `m` free nodes between fixed keys
/// has condition number ~`m^(2k)` for the k-th derivative energy (E1: `m²`, E2, tension and
/// smoothing: `m⁴`, E3: `m⁶`), and its Cholesky factorisation breaks down (or the optimiser
/// stalls far from the minimiser) once that nears `1/ε`: measured on four keys with large
/// rotations, E2 gave the discrete minimiser's energy up to ~2,700 steps per interval, an
/// energy 3% high at 10,000 and a failed factorisation at 33,000; E3 up to ~270 steps, 38%
/// high at 670 and failed factorisations from 1,300 on. The E3 minimiser through three
/// points (a parabola, energy 0) came out at energy 1.8e-11, 1.1e-7, 2.1e-6 and 3.7e-5
/// with 100, 200, 250 and 256 steps per interval: rounding grows like a high power of the
/// count there. The limits leave a factor of about 1.3 (E2) to the last good count and keep
/// E3 where its rounding is ~1e-7 of such energies.
pub fn max_steps_per_interval(energy: EnergyKind) -> usize {
    match energy {
        EnergyKind::E1 => usize::MAX,
        EnergyKind::E2 | EnergyKind::Tension(_) | EnergyKind::Smoothing(_) => 2048,
        EnergyKind::E3 => 192,
    }
}

/// The layout `lay` with at most [`max_steps_per_interval`]`(energy)` steps in every key
/// interval (uniform within it, as `lay`), or `None` when `lay` has no more than that.
pub fn coarsened(
    lay: &NodeLayout,
    key_times: &[f64],
    cyclic: bool,
    energy: EnergyKind,
) -> Option<NodeLayout> {
    let cap = max_steps_per_interval(energy);
    let nkeys = lay.key_nodes.len();
    let intervals = key_times.len() - 1;
    let steps: Vec<usize> = (0..intervals)
        .map(|i| {
            let next = if i + 1 < nkeys {
                lay.key_nodes[i + 1]
            } else {
                lay.count
            };
            next - lay.key_nodes[i]
        })
        .collect();
    if steps.iter().all(|&s| s <= cap) {
        return None;
    }
    let interior: Vec<usize> = steps.iter().map(|&s| s.min(cap) - 1).collect();
    Some(build_layout(key_times, &interior, cyclic))
}

/// Interior node counts per key interval: `steps_i = interior_i + 1` proportional to
/// `lengths` (falling back to `durations` when all lengths vanish), at least one interior node
/// each, `Σ interior_i = total_interior`.
pub fn allocate_nodes(lengths: &[f64], durations: &[f64], total_interior: usize) -> Vec<usize> {
    let k = lengths.len();
    let sum: f64 = lengths.iter().sum();
    let weights: Vec<f64> = if sum > 0.0 && sum.is_finite() {
        lengths.to_vec()
    } else {
        durations.to_vec()
    };
    let wsum: f64 = weights.iter().sum();
    let total_steps = total_interior + k;
    let target: Vec<f64> = weights
        .iter()
        .map(|w| total_steps as f64 * w / wsum)
        .collect();
    let mut steps: Vec<usize> = target
        .iter()
        .map(|&t| (t.floor() as usize).max(2))
        .collect();
    let mut s: usize = steps.iter().sum();
    // Too few: add where the target is most under-served.
    if s < total_steps {
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| {
            (target[b] - steps[b] as f64)
                .total_cmp(&(target[a] - steps[a] as f64))
                .then(a.cmp(&b))
        });
        let mut idx = 0;
        while s < total_steps {
            steps[order[idx % k]] += 1;
            s += 1;
            idx += 1;
        }
    }
    // Too many (the minimum of 2 steps pushed it over): take from the most over-served.
    while s > total_steps {
        let mut best = None;
        for i in 0..k {
            if steps[i] > 2 {
                let over = steps[i] as f64 - target[i];
                if best.is_none_or(|(_, o)| over > o) {
                    best = Some((i, over));
                }
            }
        }
        match best {
            Some((i, _)) => {
                steps[i] -= 1;
                s -= 1;
            }
            None => break,
        }
    }
    steps.iter().map(|&st| st - 1).collect()
}

/// The node layout of a discretised motion.
#[derive(Debug, Clone)]
pub struct NodeLayout {
    /// Parameters of the nodes; cyclic layouts append the period's end.
    pub times: Vec<f64>,
    /// Node index of every key.
    pub key_nodes: Vec<usize>,
    /// Key interval of every node (the interval that starts at or before it).
    pub interval: Vec<usize>,
    /// Number of nodes (without the period's end).
    pub count: usize,
}

/// Lays out `sample_count` nodes (default: 50 steps per key interval) over the key times.
pub fn layout(
    key_times: &[f64],
    chords: &[f64],
    cyclic: bool,
    sample_count: Option<usize>,
) -> Result<NodeLayout> {
    let intervals = chords.len();
    let nkeys = if cyclic { intervals } else { intervals + 1 };
    let default = if cyclic {
        DEFAULT_STEPS_PER_INTERVAL * intervals
    } else {
        DEFAULT_STEPS_PER_INTERVAL * intervals + 1
    };
    let count = sample_count.unwrap_or(default);
    if count > MAX_SAMPLE_COUNT {
        return Err(Error::new(
            ErrorKind::Limit,
            format!("sample_count = {count} exceeds the limit of {MAX_SAMPLE_COUNT} poses"),
        ));
    }
    let minimum = nkeys + intervals;
    if count < minimum {
        return Err(Error::invalid(format!(
            "sample_count = {count} is too small for {nkeys} keys: every key interval needs at \
             least one pose inside, so at least {minimum} poses"
        )));
    }
    let durations: Vec<f64> = key_times.windows(2).map(|w| w[1] - w[0]).collect();
    let interior = allocate_nodes(chords, &durations, count - nkeys);
    Ok(build_layout(key_times, &interior, cyclic))
}

/// Lays out `steps` uniform node steps in every key interval (the points of `log2(steps)`
/// subdivision rounds when `steps` is a power of two).
pub fn layout_uniform(key_times: &[f64], cyclic: bool, steps: usize) -> Result<NodeLayout> {
    let intervals = key_times.len() - 1;
    let count = steps
        .checked_mul(intervals)
        .and_then(|c| c.checked_add(usize::from(!cyclic)))
        .filter(|&c| c <= MAX_SAMPLE_COUNT)
        .ok_or_else(|| {
            Error::new(
                ErrorKind::Limit,
                format!(
                    "{steps} steps in each of {intervals} key intervals exceed the limit of \
                     {MAX_SAMPLE_COUNT} poses"
                ),
            )
        })?;
    if steps < 2 {
        return Err(Error::invalid(format!(
            "{count} poses leave a key interval without an interior pose"
        )));
    }
    Ok(build_layout(key_times, &vec![steps - 1; intervals], cyclic))
}

fn build_layout(key_times: &[f64], interior: &[usize], cyclic: bool) -> NodeLayout {
    let intervals = interior.len();
    let nkeys = if cyclic { intervals } else { intervals + 1 };
    let count = nkeys + interior.iter().sum::<usize>();
    let mut times = Vec::with_capacity(count + 1);
    let mut key_nodes = Vec::with_capacity(nkeys);
    let mut interval = Vec::with_capacity(count);
    for i in 0..intervals {
        key_nodes.push(times.len());
        let steps = interior[i] + 1;
        let (t0, t1) = (key_times[i], key_times[i + 1]);
        for j in 0..steps {
            times.push(if j == 0 {
                t0
            } else {
                t0 + (t1 - t0) * j as f64 / steps as f64
            });
            interval.push(i);
        }
    }
    if !cyclic {
        key_nodes.push(times.len());
        interval.push(intervals - 1);
    }
    times.push(key_times[intervals]);
    debug_assert_eq!(interval.len(), count);
    NodeLayout {
        times,
        key_nodes,
        interval,
        count,
    }
}
