//! The solve on the device, in f32: conjugate gradients on the normal equations
//! (`glsl/integrate_grad.comp` applies A = Dᵀ D), preconditioned by one multigrid V-cycle of
//! the map's 5-point Laplacian (`glsl/integrate_mg.comp`, levels from `levels.rs`), with the
//! vector steps and their sums in `glsl/integrate_vec.comp`. The host reads two sets of sums an
//! iteration (p·q, then r·z, Σz, Σr and r·r) and adds them in f64.
//!
//! The preconditioner: two damped Jacobi sweeps before and after each coarse correction, the
//! correction scaled by [`OVER`] (piecewise-constant aggregation under-corrects smooth errors),
//! and [`COARSE_SWEEPS`] pairs of sweeps on the coarsest level. Pre- and post-smoothing match,
//! so the cycle is symmetric, as conjugate gradients need. The constant (A's null space) is
//! projected out of each preconditioned residual.

use super::levels;
use super::plan::SolvePlan;
use crate::bake::device::Gpu;
use crate::bake::device::passes::Shader;
use crate::bake::shader::pipelines::wrap_id;
use crate::error::{Error, Result};
use crate::math::integrate::{edge_gathers, terms};
use crate::shaders::{integrate_grad as grad, integrate_mg as mg, integrate_vec as vector};
use crate::vk::pipeline::{ComputePipeline, DescriptorSets};
use crate::vk::{Buffer, BufferSpec, MemoryUse, Recording};
use std::time::{Duration, Instant};

/// The Jacobi sweeps' damping.
pub const OMEGA: f32 = 0.8;
/// The coarse correction's factor.
pub const OVER: f32 = 1.5;
/// Pairs of Jacobi sweeps on the coarsest level (at most 4 × 4 cells).
pub const COARSE_SWEEPS: usize = 20;
/// Workgroups of the vector steps (each loops over its share).
const VECTOR_GROUPS: u32 = 512;

/// What a solve found.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The zero-mean least-squares heights, row-major.
    pub heights: Vec<f32>,
    /// Conjugate-gradient iterations run.
    pub iterations: u32,
    /// ‖b − A h‖ / ‖b‖ at the end (the recurrence's residual); `None` for the transform
    /// solve, which is direct.
    pub relative_residual: Option<f64>,
    /// GPU time of every submission (timestamps), where the device has them.
    pub gpu: Option<Duration>,
    /// Pipelines, buffers and uploads.
    pub setup: Duration,
    /// The iterations' wall time.
    pub solve: Duration,
}

// The multigrid shader's modes and the four bindings each level has.
const JACOBI0: usize = 0;
const JACOBI: usize = 1;
const RESIDUAL: usize = 2;
const RESTRICT: usize = 3;
const PROLONG: usize = 4;
// (x, b, t): sweep from x into t.
const FORWARD: usize = 0;
// (t, b, x): sweep from t into x.
const BACKWARD: usize = 1;
// other = the finer level's scratch.
const FROM_FINER: usize = 2;
// other = the coarser level's solution.
const FROM_COARSER: usize = 3;

/// The specialization of `glsl/integrate_grad.comp` for `plan` in `mode` (0 FORWARD, 1 and 2 the
/// ADJOINT's interior and edges), reading the first `used` channels.
pub(super) fn grad_spec(plan: &SolvePlan, mode: u32, used: u32) -> Vec<(crate::shaders::SpecId, u32)> {
    let q_weight = |wrap| ((crate::math::integrate::regularization(plan.kernel, wrap, plan.masked).sqrt() / 16.0) as f32).to_bits();
    let mut spec = vec![
        (grad::KERNEL, plan.kernel as u32),
        (grad::HALO, plan.kernel.halo()),
        (grad::Q_WEIGHT_X, q_weight(plan.wraps[0])),
        (grad::Q_WEIGHT_Y, q_weight(plan.wraps[1])),
    ];
    spec.extend(crate::bake::shader::pipelines::kernel_constants(plan.kernel));
    spec.extend([(grad::MODE, mode), (grad::USED, used), (grad::WRAP_U, wrap_id(plan.wraps[0])), (grad::WRAP_V, wrap_id(plan.wraps[1]))]);
    spec
}

/// Solves `plan` for the targets (B_u/S_x, B_v/S_y per texel) to `tolerance` (relative
/// residual of the normal equations), or until `max_iterations`.
pub(in crate::bake) fn solve(
    gpu: &mut Gpu,
    plan: &SolvePlan,
    targets: [&[f32]; 2],
    mask: Option<&[bool]>,
    tolerance: f64,
    max_iterations: u32,
) -> Result<Solution> {
    let t_setup = Instant::now();
    let (w, h) = (plan.width, plan.height);
    let n = w as usize * h as usize;
    if targets.iter().any(|t| t.len() != n) {
        return Err(Error::Internal(format!("the targets of a {w}x{h} solve have {} and {} texels", targets[0].len(), targets[1].len())));
    }
    if mask.is_some() != plan.masked {
        return Err(Error::Internal("a solve's mask disagrees with its plan".into()));
    }
    // FORWARD, ADJOINT (interior, edges), and the ADJOINT of the gradient channels alone (the
    // right side; interior, edges).
    let grad_keys = [(0u32, 4u32), (1, 4), (2, 4), (1, 2), (2, 2)]
        .iter()
        .map(|&(mode, used)| gpu.passes.ensure(&gpu.ctx, Shader::IntegrateGrad, &grad_spec(plan, mode, used)))
        .collect::<Result<Vec<_>>>()?;
    let mut keys = |shader: Shader, id, modes: u32| -> Result<Vec<_>> {
        (0..modes).map(|m| gpu.passes.ensure(&gpu.ctx, shader, &[(id, m)])).collect()
    };
    let mg_keys = keys(Shader::IntegrateMg, mg::MODE, 5)?;
    let vec_keys = keys(Shader::IntegrateVec, vector::MODE, 4)?;
    // Without a mask the finest level's sweeps and residual take their unit weights from the
    // position (integrate_mg.comp's UNIT).
    let unit_modes: &[usize] = if plan.masked { &[] } else { &[JACOBI0, JACOBI, RESIDUAL] };
    let unit_keys = unit_modes
        .iter()
        .map(|&m| gpu.passes.ensure(&gpu.ctx, Shader::IntegrateMg, &[(mg::MODE, m as u32), (mg::UNIT, 1)]))
        .collect::<Result<Vec<_>>>()?;

    let hierarchy = levels::hierarchy(w, h, plan.wraps, mask);
    let depth = hierarchy.len();
    let bits = terms(w as usize, h as usize, plan.kernel, plan.wraps, mask);
    let gathers = edge_gathers(w as usize, h as usize, plan.kernel, plan.wraps, plan.masked, &bits);
    let edge_words = gathers.words();
    let edge_groups = [(gathers.texels.len() as u32).div_ceil(64).max(1), 1, 1];
    let groups = VECTOR_GROUPS.min(w.saturating_mul(h).div_ceil(256)).max(1);
    // The plan's buffers, in its order, then the edge gathers and the sums.
    let mut specs: Vec<BufferSpec> = plan.buffers.iter().map(|b| BufferSpec { size: b.bytes, usage: b.usage, name: b.name }).collect();
    specs.push(BufferSpec { size: edge_words.len() as u64 * 4, usage: MemoryUse::Upload, name: "integrate edge gathers" });
    specs.push(BufferSpec { size: groups as u64 * 16, usage: MemoryUse::Readback, name: "integrate sums" });
    let mut buffers = Buffer::group(&gpu.ctx, &specs, gpu.min_block())?;
    let mut take = buffers.drain(..);
    let mut next = || take.next().ok_or_else(|| Error::Internal("the solve's buffer group came back short".into()));
    let (mut tx, mut ty, mut term_bits) = (next()?, next()?, next()?);
    let chans = [next()?, next()?, next()?, next()?];
    let mut x = next()?;
    let (r, p, q, z) = (next()?, next()?, next()?, next()?);
    // A level's weights (the finest level's only with a mask) and, below the finest, its
    // solution, right side and scratch.
    struct Grid {
        weights: Option<[Buffer; 2]>,
        coarse: Option<[Buffer; 3]>,
    }
    let mut grids = Vec::with_capacity(depth);
    grids.push(Grid { weights: if plan.masked { Some([next()?, next()?]) } else { None }, coarse: None });
    for _ in 1..depth {
        let weights = Some([next()?, next()?]);
        grids.push(Grid { weights, coarse: Some([next()?, next()?, next()?]) });
    }
    let (mut edges, mut sums) = (next()?, next()?);
    drop(take);

    // The targets where their channel has a term, 0 elsewhere (the adjoint reads them as they are).
    for (k, (buffer, values)) in [(&mut tx, targets[0]), (&mut ty, targets[1])].into_iter().enumerate() {
        for ((dst, v), b) in buffer.as_f32_mut()[..n].iter_mut().zip(values).zip(&bits) {
            *dst = if b & (1 << k) != 0 { *v } else { 0.0 };
        }
        buffer.flush()?;
    }
    term_bits.as_u32_mut()[..n].copy_from_slice(&bits);
    term_bits.flush()?;
    drop(bits);
    edges.as_u32_mut()[..edge_words.len()].copy_from_slice(&edge_words);
    edges.flush()?;
    drop(edge_words);
    x.as_f32_mut().fill(0.0);
    x.flush()?;
    for (grid, level) in grids.iter_mut().zip(&hierarchy) {
        for (buffer, values) in grid.weights.iter_mut().flatten().zip([&level.wr, &level.wd]) {
            buffer.as_f32_mut().copy_from_slice(values);
            buffer.flush()?;
        }
    }

    let mut grads = Vec::with_capacity(grad_keys.len());
    for key in &grad_keys {
        grads.push(gpu.passes.get(key)?);
    }
    let (forward, adjoint, right_side) = (grads[0], [grads[1], grads[2]], [grads[3], grads[4]]);
    forward.bind(&[&p, &chans[0], &chans[1], &chans[2], &chans[3], &term_bits, &edges]);
    for pipeline in adjoint {
        pipeline.bind(&[&q, &chans[0], &chans[1], &chans[2], &chans[3], &term_bits, &edges]);
    }
    for pipeline in right_side {
        pipeline.bind(&[&r, &tx, &ty, &chans[2], &chans[3], &term_bits, &edges]);
    }

    let mut mgs = Vec::with_capacity(5);
    for key in &mg_keys {
        mgs.push(gpu.passes.get(key)?);
    }
    let mut units = Vec::with_capacity(unit_keys.len());
    for key in &unit_keys {
        units.push(gpu.passes.get(key)?);
    }
    // Level l's (x, b, t): level 0 preconditions the residual into z, with A·p (read by the
    // update before each preconditioning) as its scratch.
    let xbt = |l: usize| -> [&Buffer; 3] {
        match &grids[l].coarse {
            None => [&z, &r, &q],
            Some([cx, cb, ct]) => [cx, cb, ct],
        }
    };
    let mut mg_sets: Vec<DescriptorSets> = Vec::with_capacity(5 + units.len());
    for pipeline in mgs.iter().chain(&units) {
        let sets = pipeline.sets(4 * depth, "integrate multigrid")?;
        for (l, grid) in grids.iter().enumerate() {
            let [lx, lb, lt] = xbt(l);
            // The unit-weight pipelines never read the finest level's weights: any buffer binds.
            let [wr, wd] = grid.weights.as_ref().map_or([&r, &r], |[a, b]| [a, b]);
            let finer = if l > 0 { xbt(l - 1)[2] } else { lt };
            let coarser = if l + 1 < depth { xbt(l + 1)[0] } else { lx };
            sets.bind(FORWARD * depth + l, &[lx, lb, lt, wr, wd, lt]);
            sets.bind(BACKWARD * depth + l, &[lt, lb, lx, wr, wd, lt]);
            sets.bind(FROM_FINER * depth + l, &[lx, lb, lt, wr, wd, finer]);
            sets.bind(FROM_COARSER * depth + l, &[lx, lb, lt, wr, wd, coarser]);
        }
        mg_sets.push(sets);
    }
    let mut vecs = Vec::with_capacity(4);
    for key in &vec_keys {
        let pipeline = gpu.passes.get(key)?;
        pipeline.bind(&[&x, &r, &p, &q, &z, &sums]);
        vecs.push(pipeline);
    }

    let sizes = &plan.levels;
    let seams = |axis: usize, n: u32| u32::from(plan.wraps[axis] == crate::vocab::Wrap::Repeat && n > 1) << axis;
    let cycle = Cycle { mg: &mgs, units: &units, sets: &mg_sets, sizes, depth, seams: seams(0, w) | seams(1, h) };
    let grad_push = grad::Push { width: w, height: h }.words();
    let grid_groups = [w.div_ceil(8), h.div_ceil(8), 1];
    let vec_push = |alpha: f64, beta: f64, mean: f64| {
        vector::Push { count: n as u32, alpha: alpha as f32, beta: beta as f32, mean: mean as f32 }.words()
    };
    let vec_groups = [groups, 1, 1];
    let setup = t_setup.elapsed();

    let t_solve = Instant::now();
    let mut gpu_time: Option<Duration> = Some(Duration::ZERO);
    let mut add_time = |d: Option<Duration>| gpu_time = gpu_time.and_then(|t| d.map(|d| t + d));
    let (submitter, progress) = (&mut gpu.submitter, &mut gpu.progress);
    let read_sums = |sums: &mut Buffer| -> Result<[f64; 4]> {
        let words = sums.read_f32()?;
        let mut out = [0.0f64; 4];
        for g in words.chunks_exact(4).take(groups as usize) {
            for (o, v) in out.iter_mut().zip(g) {
                *o += *v as f64;
            }
        }
        Ok(out)
    };

    // z = M r, then the sums r·z, Σz, Σr and r·r.
    let precondition = |rec: &Recording<'_>| {
        cycle.record(rec, 0);
        rec.barrier();
        rec.dispatch(vecs[2], &vec_push(0.0, 0.0, 0.0), vec_groups);
    };
    // b = Dᵀ t into r (x = 0, so r = b), then z = M r and its sums.
    add_time(submitter.submit(|rec| {
        rec.dispatch(right_side[0], &grad_push, grid_groups);
        rec.dispatch(right_side[1], &grad_push, edge_groups);
        rec.barrier();
        precondition(rec);
    })?);
    let s = read_sums(&mut sums)?;
    let b_norm = s[3].sqrt();
    let mut relative = 0.0;
    let mut iterations = 0;
    if b_norm > 0.0 && b_norm.is_finite() {
        let mut mean = s[1] / n as f64;
        let mut rz = s[0] - mean * s[2];
        let mut beta = 0.0;
        relative = 1.0;
        while iterations < max_iterations {
            iterations += 1;
            add_time(submitter.submit(|rec| {
                rec.dispatch(vecs[3], &vec_push(0.0, beta, mean), vec_groups);
                rec.barrier();
                rec.dispatch(forward, &grad_push, grid_groups);
                rec.barrier();
                rec.dispatch(adjoint[0], &grad_push, grid_groups);
                rec.dispatch(adjoint[1], &grad_push, edge_groups);
                rec.barrier();
                rec.dispatch(vecs[1], &vec_push(0.0, 0.0, 0.0), vec_groups);
            })?);
            let pq = read_sums(&mut sums)?[0];
            if !(pq > 0.0 && pq.is_finite() && rz.is_finite()) {
                // Breakdown: the direction has no curvature left (converged to rounding).
                break;
            }
            let alpha = rz / pq;
            add_time(submitter.submit(|rec| {
                rec.dispatch(vecs[0], &vec_push(alpha, 0.0, 0.0), vec_groups);
                rec.barrier();
                precondition(rec);
            })?);
            let s = read_sums(&mut sums)?;
            // Iterations as the units: the solve stops at the tolerance, so `total` is a bound.
            crate::bake::progress::report(progress, "height", iterations as u64, max_iterations as u64)?;
            relative = s[3].sqrt() / b_norm;
            if relative <= tolerance || !relative.is_finite() {
                break;
            }
            mean = s[1] / n as f64;
            let rz_next = s[0] - mean * s[2];
            beta = rz_next / rz;
            rz = rz_next;
        }
    }
    let solve = t_solve.elapsed();
    if !relative.is_finite() {
        return Err(Error::Internal(format!("the height solve of a {w}x{h} map diverged")));
    }
    let heights = x.read_f32()?[..n].to_vec();
    Ok(Solution { heights, iterations, relative_residual: Some(relative), gpu: gpu_time, setup, solve })
}

/// The V-cycle's pipelines (each mode's, then the finest level's unit-weight JACOBI0, JACOBI
/// and RESIDUAL where the map has no mask), their sets, the levels' sizes and the finest
/// level's seams.
struct Cycle<'a> {
    mg: &'a [&'a ComputePipeline],
    units: &'a [&'a ComputePipeline],
    sets: &'a [DescriptorSets],
    sizes: &'a [(u32, u32)],
    depth: usize,
    seams: u32,
}

impl Cycle<'_> {
    fn step(&self, rec: &Recording<'_>, mode: usize, kind: usize, l: usize, other: (u32, u32), factor: f32) {
        let (w, h) = self.sizes[l];
        let push = mg::Push { width: w, height: h, other_width: other.0, other_height: other.1, factor, seams: self.seams }.words();
        // The unit pipelines' sets follow the modes' (JACOBI0, JACOBI, RESIDUAL are modes 0–2).
        let (pipeline, sets) = match self.units.get(mode).filter(|_| l == 0 && mode <= RESIDUAL) {
            Some(unit) => (*unit, &self.sets[self.mg.len() + mode]),
            None => (self.mg[mode], &self.sets[mode]),
        };
        rec.dispatch_at(pipeline, sets, kind * self.depth + l, &push, [w.div_ceil(8), h.div_ceil(8), 1]);
        rec.barrier();
    }

    /// Records the cycle from level `l` down: x_l ≈ L_l⁻¹ b_l.
    fn record(&self, rec: &Recording<'_>, l: usize) {
        let none = (0, 0);
        if l + 1 == self.depth {
            self.step(rec, JACOBI0, BACKWARD, l, none, OMEGA);
            for _ in 0..COARSE_SWEEPS {
                self.step(rec, JACOBI, FORWARD, l, none, OMEGA);
                self.step(rec, JACOBI, BACKWARD, l, none, OMEGA);
            }
            return;
        }
        self.step(rec, JACOBI0, FORWARD, l, none, OMEGA);
        self.step(rec, JACOBI, BACKWARD, l, none, OMEGA);
        self.step(rec, RESIDUAL, FORWARD, l, none, OMEGA);
        self.step(rec, RESTRICT, FROM_FINER, l + 1, self.sizes[l], 1.0);
        self.record(rec, l + 1);
        self.step(rec, PROLONG, FROM_COARSER, l, self.sizes[l + 1], OVER);
        self.step(rec, JACOBI, FORWARD, l, none, OMEGA);
        self.step(rec, JACOBI, BACKWARD, l, none, OMEGA);
    }
}
