//! A test-only harness that evaluates the shipped WGSL closures (`shaders/closures.wgsl`) on the
//! device, one closure per entry point, so the closure tables of `tests/closures/` can run on
//! the GPU twins as well as on `fluidbed::physics::closures`.
//!
//! The shader is composed exactly as the passes compose theirs (`fluidbed::gpu::compose`: the
//! generated prelude, `common.wgsl`, `closures.wgsl`), followed by generated entry points
//! `eval_<closure>` that read one call's arguments from `closure_args` ([`ARGS_PER_CALL`] f32
//! per call) and write the closure's value to `closure_values`. A closure that reads `params`
//! (the implicit packing stress) gets the `Params` the caller passes as the uniform.

use fluidbed::gpu::buffers::read_vec;
use fluidbed::gpu::{compose, compute_pipeline, GpuContext, Shader, CLOSURES_WGSL};
use fluidbed::params::Params;
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// f32 slots per call in `closure_args` (the longest closure, the bounded granular temperature,
/// takes 13: a velocity gradient counts 4).
pub const ARGS_PER_CALL: usize = 16;

/// Workgroup size of the `eval_*` entry points.
const WORKGROUP: u32 = 64;

/// One argument of a WGSL closure as the harness passes it.
#[derive(Clone, Copy)]
enum Arg {
    /// One f32 slot.
    Scalar,
    /// A `VelocityGradient` from four slots (dudx, dudy, dvdx, dvdy).
    Gradient,
}
use Arg::{Gradient as G, Scalar as F};

/// Every closure of `closures.wgsl` the tables call, with its WGSL argument list.
const CLOSURES: &[(&str, &[Arg])] = &[
    ("drag_over_solids_fraction", &[F, F, F, F, F]),
    ("radial_distribution", &[F, F, F]),
    ("solid_pressure", &[F, F, F, F, F]),
    ("bulk_viscosity", &[F, F, F, F, F, F]),
    ("shear_viscosity", &[F, F, F, F, F, F]),
    ("shear_viscosity_kinetic", &[F, F, F, F, F, F]),
    ("shear_viscosity_collisional", &[F, F, F, F, F, F]),
    ("free_path_factor", &[F, F]),
    ("shear_viscosity_free_path_limited", &[F, F, F, F, F, F, F]),
    ("collisional_dissipation", &[F, F, F, F, F, F]),
    ("divergence", &[G]),
    ("strain_rate_squared", &[G]),
    ("compression_heating_bound", &[G, F, F]),
    ("collisional_impulse_bound", &[G, F, F, F, F, F, F]),
    (
        "bounded_granular_temperature",
        &[F, G, F, F, F, F, F, F, F, F],
    ),
    ("mppic_stress", &[F, F, F, F, F]),
    ("packing_limiter_stress", &[F, F, F, F, F, F]),
    ("frictional_pressure", &[F, F, F, F, F, F]),
    ("frictional_stiffness", &[F, F, F, F, F, F]),
    ("mppic_stiffness", &[F, F, F, F, F]),
    ("implicit_packing_stress", &[F]),
    ("packing_stress_stiffness", &[F]),
    ("overpacked_stiffness", &[]),
];

/// The harness's own WGSL, after the shipped files: the two buffers and one entry point per
/// closure.
fn entry_points() -> String {
    let mut s = format!(
        "// ---- closure harness (tests/common/wgsl_harness.rs) ----\n\
         @group(0) @binding(1) var<storage, read> closure_args: array<f32>;\n\
         @group(0) @binding(2) var<storage, read_write> closure_values: array<f32>;\n\
         fn harness_arg(call: u32, k: u32) -> f32 {{\n\
         \x20   return closure_args[call * {ARGS_PER_CALL}u + k];\n\
         }}\n\
         fn harness_gradient(call: u32, k: u32) -> VelocityGradient {{\n\
         \x20   return VelocityGradient(harness_arg(call, k), harness_arg(call, k + 1u),\n\
         \x20                           harness_arg(call, k + 2u), harness_arg(call, k + 3u));\n\
         }}\n"
    );
    for (name, args) in CLOSURES {
        let mut slot = 0;
        let mut list = Vec::new();
        for a in *args {
            match a {
                Arg::Scalar => {
                    list.push(format!("harness_arg(call, {slot}u)"));
                    slot += 1;
                }
                Arg::Gradient => {
                    list.push(format!("harness_gradient(call, {slot}u)"));
                    slot += 4;
                }
            }
        }
        assert!(slot <= ARGS_PER_CALL, "{name} takes {slot} slots");
        s.push_str(&format!(
            "@compute @workgroup_size({WORKGROUP})\n\
             fn eval_{name}(@builtin(global_invocation_id) gid: vec3<u32>) {{\n\
             \x20   let call = gid.x;\n\
             \x20   if (call >= arrayLength(&closure_values)) {{\n\
             \x20       return;\n\
             \x20   }}\n\
             \x20   closure_values[call] = {name}({});\n\
             }}\n",
            list.join(", ")
        ));
    }
    s
}

/// The harness shader: the product's composition of `closures.wgsl`, then [`entry_points`].
pub fn shader_source() -> String {
    compose(&[CLOSURES_WGSL, &entry_points()])
}

/// The device, the compiled harness and one pipeline per closure.
pub struct ClosureHarness {
    ctx: GpuContext,
    shader: Shader,
    pipelines: HashMap<&'static str, wgpu::ComputePipeline>,
    params: wgpu::Buffer,
    /// The same `Params` as storage (`storage_params`, common.wgsl).
    storage_params: wgpu::Buffer,
}

impl ClosureHarness {
    /// Compile the harness on `ctx` (`Err`: naga's or the device's message).
    pub fn new(ctx: GpuContext) -> Result<ClosureHarness, String> {
        let shader = Shader::new(&ctx, "closure harness", &shader_source())?;
        let mut pipelines = HashMap::new();
        for (name, _) in CLOSURES {
            let entry = format!("eval_{name}");
            pipelines.insert(*name, compute_pipeline(&ctx, &shader.module, &entry)?);
        }
        let params_buffer = |label, usage| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<Params>() as u64,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let params = params_buffer("harness params", wgpu::BufferUsages::UNIFORM);
        let storage_params = params_buffer("harness storage params", wgpu::BufferUsages::STORAGE);
        Ok(ClosureHarness {
            ctx,
            shader,
            pipelines,
            params,
            storage_params,
        })
    }

    /// `closure` of `closures.wgsl` at each call of `calls` (its arguments in WGSL order, a
    /// gradient as four values), with `params` as the uniform: the values, in call order.
    pub fn eval(&self, closure: &str, calls: &[&[f32]], params: &Params) -> Vec<f32> {
        let pipeline = self
            .pipelines
            .get(closure)
            .unwrap_or_else(|| panic!("the harness has no entry point for {closure}"));
        let n = calls.len().max(1);
        let mut args = vec![0.0f32; n * ARGS_PER_CALL];
        for (k, call) in calls.iter().enumerate() {
            assert!(call.len() <= ARGS_PER_CALL, "{closure}: too many arguments");
            args[k * ARGS_PER_CALL..k * ARGS_PER_CALL + call.len()].copy_from_slice(call);
        }
        let device = &self.ctx.device;
        let storage = |label, bytes: usize, extra| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                mapped_at_creation: false,
            })
        };
        let args_buffer = storage("closure_args", 4 * args.len(), wgpu::BufferUsages::empty());
        let values = storage("closure_values", 4 * n, wgpu::BufferUsages::COPY_SRC);
        self.ctx
            .queue
            .write_buffer(&args_buffer, 0, bytemuck::cast_slice(&args));
        self.ctx
            .queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(params));
        self.ctx
            .queue
            .write_buffer(&self.storage_params, 0, bytemuck::bytes_of(params));
        // Bind what the entry point uses, by name (an unused binding is not in its layout).
        let entry = format!("eval_{closure}");
        let bindings = self.shader.bindings(&entry).unwrap();
        let entries: Vec<wgpu::BindGroupEntry> = bindings
            .iter()
            .map(|b| wgpu::BindGroupEntry {
                binding: b.binding,
                resource: match b.name.as_str() {
                    "params" => self.params.as_entire_binding(),
                    "storage_params" => self.storage_params.as_entire_binding(),
                    "closure_args" => args_buffer.as_entire_binding(),
                    "closure_values" => values.as_entire_binding(),
                    other => panic!("{entry} binds {other}, which the harness does not have"),
                },
            })
            .collect();
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&entry),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP), 1, 1);
        }
        self.ctx.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            panic!("{entry}: {e}");
        }
        let out: Vec<f32> = read_vec(&self.ctx, &values, n).unwrap();
        out[..calls.len()].to_vec()
    }
}

/// The harness on the preferred adapter, built once per test process and shared by the tests
/// (building it compiles every entry point, the slow part on lavapipe). `None` after printing
/// "skipping <test_name>: ..." when there is no adapter; under FLUIDBED_REQUIRE_GPU=1 that
/// panics instead (`require_gpu_or_skip`). A harness that fails to compile is a failure.
pub fn closure_harness(test_name: &str) -> Option<&'static Mutex<ClosureHarness>> {
    static HARNESS: OnceLock<Option<Mutex<ClosureHarness>>> = OnceLock::new();
    // The test that looks for the adapter prints its own skip line with the reason.
    let mut looked = false;
    let harness = HARNESS.get_or_init(|| {
        looked = true;
        fluidbed::gpu::require_gpu_or_skip(test_name).map(|ctx| {
            println!("closure harness on {}", ctx.describe());
            let h = ClosureHarness::new(ctx)
                .unwrap_or_else(|e| panic!("{test_name}: the closure harness does not build: {e}"));
            Mutex::new(h)
        })
    });
    if harness.is_none() && !looked {
        println!("skipping {test_name}: no GPU adapter");
    }
    harness.as_ref()
}
