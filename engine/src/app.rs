//! [`App`]: owns the World and the frame Schedule; `update` advances time, `render` runs
//! the pipeline once and hands back the frame.

use crate::assets::{Assets, Handle};
use crate::error::{LimnerError, Result};
use crate::frame::{Frame, OutputEncoding, RenderTarget};
use crate::light::AmbientLight;
use crate::material::Material;
use crate::mesh::Mesh;
use crate::pipeline::{
    ActiveView, ColorBuffer, FrameErrors, ProjectedGeometry, RenderStats, VisibilityBuffer,
    VisibleSet,
};
use crate::profiler::{FrameStats, ProfileHistory, ProfileSummary, Profiler, StageSystems};
use crate::stage::{BuiltIn, FrameSchedule, Stage};
use crate::texture::Texture;
use crate::threads::WorkerPool;
use crate::time::Time;
use bevy_ecs::prelude::*;

/// Adds systems and resources to an [`App`] (the CPU pipeline is one).
pub trait Plugin {
    /// Registers what the plugin provides.
    fn build(&self, app: &mut App);
}

/// How the frame Schedule runs its systems (see [`App::set_system_execution`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SystemExecution {
    /// One after another on a worker thread of the [`WorkerPool`] (the default). The stages
    /// are a chain and each built-in stage spreads its own work over the pool, so there is
    /// nothing to run side by side: handing every system to a task-pool thread and back cost
    /// about 2 % of a 10 000-triangle frame, and handing each stage's loops from the calling
    /// thread to the workers up to 1 % more. While the World holds non-`Send` data (which must
    /// stay on the thread that inserted it), the systems run on the thread that calls
    /// [`App::render`] instead.
    #[default]
    Sequential,
    /// bevy's multi-threaded executor: systems of one stage that touch different data run at
    /// the same time on bevy's task pool (for apps with heavy systems of their own).
    Parallel,
}

/// A scene and the pipeline that renders it.
///
/// ```
/// use limner_engine::prelude::*;
/// let mut app = App::new(64, 48).unwrap();
/// assert_eq!(app.world().resource::<RenderTarget>().width(), 64);
/// ```
pub struct App {
    world: World,
    schedule: Schedule,
    execution: SystemExecution,
    /// The cameras, for [`App::offscreen_views`] (kept: a new query state every frame
    /// would allocate every frame).
    cameras: QueryState<(Entity, &'static crate::Camera)>,
}

impl App {
    /// An app rendering `width × height` frames, with empty asset stores and the eight
    /// stages configured but no systems (add a pipeline plugin, e.g. limner's `CpuPipeline`).
    pub fn new(width: u32, height: u32) -> Result<Self> {
        let target = RenderTarget::new(width, height)?;
        let mut world = World::new();
        world.insert_resource(target);
        world.init_resource::<Time>();
        world.init_resource::<Assets<Mesh>>();
        world.init_resource::<Assets<Material>>();
        world.init_resource::<Assets<Texture>>();
        world.init_resource::<crate::TextureFiltering>();
        world.init_resource::<Assets<crate::animation::AnimationClip>>();
        world.init_resource::<AmbientLight>();
        world.init_resource::<RenderStats>();
        world.init_resource::<FrameErrors>();
        world.init_resource::<ActiveView>();
        world.init_resource::<crate::pipeline::ViewPass>();
        world.init_resource::<crate::pipeline::FrameViews>();
        world.init_resource::<VisibleSet>();
        world.init_resource::<crate::pipeline::ShadowViews>();
        world.init_resource::<crate::pipeline::ShadowGeometry>();
        world.init_resource::<crate::pipeline::ShadowMaps>();
        world.init_resource::<crate::pipeline::DeviceShadowStats>();
        world.init_resource::<ProjectedGeometry>();
        world.init_resource::<crate::pipeline::DrawTable>();
        world.init_resource::<VisibilityBuffer>();
        world.init_resource::<ColorBuffer>();
        world.init_resource::<crate::pipeline::BlendLayer>();
        world.init_resource::<Frame>();
        world.init_resource::<OutputEncoding>();
        world.init_resource::<crate::Antialiasing>();
        world.init_resource::<WorkerPool>();
        world.init_resource::<Profiler>();
        world.init_resource::<ProfileHistory>();
        world.init_resource::<FrameStats>();
        #[cfg(feature = "tracy")]
        install_tracy();
        let mut schedule = Schedule::new(FrameSchedule);
        schedule.set_executor(bevy_ecs::schedule::SingleThreadedExecutor::new());
        schedule.configure_sets(
            (
                Stage::Modeling,
                Stage::Transform,
                Stage::Visibility,
                Stage::Projection,
                Stage::Rasterization,
                Stage::Shading,
                Stage::Texturing,
                Stage::Output,
            )
                .chain(),
        );
        for stage in Stage::ALL {
            schedule.configure_sets(BuiltIn(stage).in_set(stage));
        }
        // The scene changes once per frame; the view stages run once per view.
        let first_pass = |pass: Res<crate::pipeline::ViewPass>| pass.is_first();
        schedule.configure_sets((Stage::Modeling, Stage::Transform).run_if(first_pass));
        let cameras = world.query::<(Entity, &crate::Camera)>();
        Ok(Self {
            world,
            schedule,
            execution: SystemExecution::Sequential,
            cameras,
        })
    }

    /// Adds a plugin's systems and resources.
    pub fn add_plugin(&mut self, plugin: impl Plugin) -> &mut Self {
        plugin.build(self);
        self
    }

    /// Adds user systems to a stage: a system, a tuple of them, or `(a, b).chained()`.
    /// They run after the stages before it and after the stage's built-in systems, so they
    /// see what the stage produced; the profiler times each of them.
    pub fn add_systems<M>(&mut self, stage: Stage, systems: impl StageSystems<M>) -> &mut Self {
        let profiler = self.world.resource::<Profiler>().clone();
        let configs = systems.into_stage_configs(stage, &profiler);
        self.schedule
            .add_systems(configs.in_set(stage).after(BuiltIn(stage)));
        self
    }

    /// Adds a pipeline's own systems to a stage (for plugins such as the CPU pipeline).
    pub fn add_builtin_systems<M>(
        &mut self,
        stage: Stage,
        systems: impl StageSystems<M>,
    ) -> &mut Self {
        let profiler = self.world.resource::<Profiler>().clone();
        let configs = systems.into_stage_configs(stage, &profiler);
        self.schedule.add_systems(configs.in_set(BuiltIn(stage)));
        self
    }

    /// The World: entities, components, resources.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Mutable World.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The frame Schedule. Systems added here directly are not profiled; prefer
    /// [`App::add_systems`].
    pub fn schedule_mut(&mut self) -> &mut Schedule {
        &mut self.schedule
    }

    /// Spawns an entity with the given components.
    pub fn spawn(&mut self, bundle: impl Bundle) -> Entity {
        self.world.spawn(bundle).id()
    }

    /// Stores a mesh.
    pub fn add_mesh(&mut self, mesh: Mesh) -> Handle<Mesh> {
        self.world.resource_mut::<Assets<Mesh>>().add(mesh)
    }

    /// Stores a material.
    pub fn add_material(&mut self, material: Material) -> Handle<Material> {
        self.world.resource_mut::<Assets<Material>>().add(material)
    }

    /// Stores a texture.
    pub fn add_texture(&mut self, texture: Texture) -> Handle<Texture> {
        self.world.resource_mut::<Assets<Texture>>().add(texture)
    }

    /// Changes the frame size (checked like [`App::new`]).
    pub fn resize(&mut self, width: u32, height: u32) -> Result<()> {
        let target = RenderTarget::new(width, height)?;
        self.world.insert_resource(target);
        Ok(())
    }

    /// Sets the texture filtering both backends use (mipmaps on or off, anisotropy);
    /// an anisotropy above 16 is an error.
    pub fn set_texture_filtering(&mut self, filtering: crate::TextureFiltering) -> Result<()> {
        if !(1..=16).contains(&filtering.anisotropy) {
            return Err(LimnerError::InvalidParameter {
                name: "anisotropy",
                value: filtering.anisotropy.to_string(),
                expected: "1 to 16",
            });
        }
        self.world.insert_resource(filtering);
        Ok(())
    }

    /// Sets the frame's anti-aliasing (multisampling and supersampling, for every view).
    pub fn set_antialiasing(&mut self, antialiasing: crate::Antialiasing) -> &mut Self {
        self.world.insert_resource(antialiasing);
        self
    }

    /// Runs the stages' parallel loops on exactly `threads` worker threads (by default they
    /// use rayon's global pool). Frames are bit-identical whatever the count.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        let pool = WorkerPool::new(threads)?;
        self.world.insert_resource(pool);
        Ok(())
    }

    /// Chooses how the frame Schedule runs its systems; frames are the same either way.
    pub fn set_system_execution(&mut self, execution: SystemExecution) -> &mut Self {
        match execution {
            SystemExecution::Sequential => self
                .schedule
                .set_executor(bevy_ecs::schedule::SingleThreadedExecutor::new()),
            SystemExecution::Parallel => self
                .schedule
                .set_executor(bevy_ecs::schedule::MultiThreadedExecutor::new()),
        };
        self.execution = execution;
        self
    }

    /// Puts the clock in fixed-timestep mode with steps of `step` seconds (`None`: back to
    /// following every `update`); see [`Time`]. A step must be finite and > 0.
    pub fn set_fixed_timestep(&mut self, step: Option<f64>) -> Result<()> {
        if let Some(s) = step
            && !(s > 0.0 && s.is_finite())
        {
            return Err(LimnerError::InvalidParameter {
                name: "fixed timestep",
                value: s.to_string(),
                expected: "finite and > 0 seconds",
            });
        }
        self.world.resource_mut::<Time>().set_fixed_step(step);
        Ok(())
    }

    /// Advances the clock by `dt` seconds; the next [`App::render`] sees it as `Time::delta`.
    pub fn update(&mut self, dt: f32) -> Result<()> {
        if !(dt >= 0.0 && dt.is_finite()) {
            return Err(LimnerError::InvalidTimeStep(dt));
        }
        self.world.resource_mut::<Time>().advance(dt);
        Ok(())
    }

    /// Runs the frame schedule and returns the finished frame, or the errors the stages
    /// reported (one as itself, several as [`LimnerError::Several`], in the order they were
    /// reported): Modeling and Transform once, the view stages once per view (every active
    /// camera with a texture target first, by order, each copied into its texture; then the
    /// frame's camera). The counters add up over the views; the profiler records every
    /// view's pass (`FrameProfile::views`, and each system sample's `view`).
    pub fn render(&mut self) -> Result<&Frame> {
        self.world.resource_mut::<Time>().begin_frame();
        *self.world.resource_mut::<RenderStats>() = RenderStats::default();
        self.world.resource_mut::<FrameErrors>().0.clear();
        let profiler = self.world.resource::<Profiler>().clone();
        let frame = self.world.resource::<Time>().frame();
        let start = profiler.begin_frame();
        let offscreen = self.offscreen_views();
        // Last frame's vector, refilled (no allocation per frame).
        let mut views =
            std::mem::take(&mut self.world.resource_mut::<crate::pipeline::FrameViews>().0);
        views.clear();
        let count = offscreen.len() as u32 + 1;
        // The recycled profile's pass list, overwritten pass by pass (`run_view`).
        let mut profiles = (profiler.take_views(), 0);
        let frame_target = *self.world.resource::<RenderTarget>();
        for (index, (camera, texture)) in offscreen.into_iter().enumerate() {
            let size = self
                .world
                .resource::<Assets<Texture>>()
                .get(texture)
                .map(|t| (t.width(), t.height()));
            let Some((width, height)) = size else {
                self.world
                    .resource_mut::<FrameErrors>()
                    .push(LimnerError::MissingAsset {
                        kind: "texture",
                        index: texture.index(),
                        entity: format!("{camera} (camera target)"),
                    });
                continue;
            };
            match RenderTarget::new(width, height) {
                Ok(target) => self.world.insert_resource(target),
                Err(e) => {
                    self.world.resource_mut::<FrameErrors>().push(e);
                    continue;
                }
            }
            self.world.insert_resource(crate::pipeline::ViewPass {
                camera: Some(camera),
                index: index as u32,
                count,
            });
            self.run_view(
                crate::CameraTarget::Texture(texture),
                &mut views,
                &mut profiles,
            );
            // The picture goes straight from the frame into the texture (no copy between).
            let copied =
                self.world.resource_scope(
                    |world, mut textures: Mut<Assets<Texture>>| match textures.get_mut(texture) {
                        Some(t) => t.set_rgba8(world.resource::<Frame>().color()),
                        None => Ok(()),
                    },
                );
            if let Err(e) = copied {
                self.world.resource_mut::<FrameErrors>().push(e);
            }
        }
        self.world.insert_resource(frame_target);
        self.world.insert_resource(crate::pipeline::ViewPass {
            camera: None,
            index: count - 1,
            count,
        });
        self.run_view(crate::CameraTarget::Frame, &mut views, &mut profiles);
        let mut total = RenderStats::default();
        for view in &views {
            total += view.stats;
        }
        *self.world.resource_mut::<RenderStats>() = total;
        self.world.resource_mut::<crate::pipeline::FrameViews>().0 = views;
        if profiler.enabled() {
            let counters = *self.world.resource::<RenderStats>();
            let (mut profiles, passes) = profiles;
            profiles.truncate(passes);
            let profile = profiler.end_frame(frame, start, counters, profiles);
            // `FrameStats` keeps a copy in its own vectors; the history the profile itself,
            // and the profile it drops is recycled: no allocation per frame once warm.
            let dropped = self
                .world
                .resource_scope(|world, mut history: Mut<ProfileHistory>| {
                    let mut stats = world.resource_mut::<FrameStats>();
                    match &mut stats.0 {
                        Some(last) => last.clone_from(&profile),
                        None => stats.0 = Some(profile.clone()),
                    }
                    history.push(profile)
                });
            if let Some(dropped) = dropped {
                profiler.recycle(dropped);
            }
        }
        self.world.resource_mut::<Time>().end_frame();
        // What bevy's App::update does once per update: forget the removals and changes
        // recorded before last frame (else every despawn's removal events stay forever, a
        // leak in long runs; tests/soak.rs).
        self.world.clear_trackers();
        let mut errors = self.world.resource_mut::<FrameErrors>();
        if !errors.0.is_empty() {
            // Each view pass reports what it finds: the same error once, in first order.
            let mut unique: Vec<LimnerError> = Vec::with_capacity(errors.0.len());
            for e in errors.0.drain(..) {
                if !unique.contains(&e) {
                    unique.push(e);
                }
            }
            return Err(match unique.len() {
                1 => unique.remove(0),
                _ => LimnerError::Several(unique),
            });
        }
        Ok(self.world.resource::<Frame>())
    }

    /// Runs one view's pass and records its counters and time (and, while profiling, its
    /// profile: the profiler's pass ends here).
    fn run_view(
        &mut self,
        target: crate::CameraTarget,
        views: &mut Vec<crate::pipeline::ViewStats>,
        (profiles, used): &mut (Vec<crate::profiler::ViewProfile>, usize),
    ) {
        *self.world.resource_mut::<RenderStats>() = RenderStats::default();
        let start = std::time::Instant::now();
        self.run_schedule();
        let view = crate::pipeline::ViewStats {
            camera: self.world.resource::<ActiveView>().0.map(|v| v.camera),
            target,
            stats: *self.world.resource::<RenderStats>(),
            time_ns: start.elapsed().as_nanos() as u64,
        };
        views.push(view);
        let profiler = self.world.resource::<Profiler>();
        if profiler.enabled() {
            profiler.end_pass();
            if profiles.len() == *used {
                profiles.push(Default::default());
            }
            self.view_profile(&view, &mut profiles[*used]);
            *used += 1;
        }
    }

    /// A pass's profile as the world shows it after the pass: the view and its shadow views
    /// (the CPU pipeline's times are the profiler's, filled in when the frame ends; the GPU
    /// backend's are its own measurements, [`crate::pipeline::DeviceShadowStats`]).
    fn view_profile(
        &self,
        view: &crate::pipeline::ViewStats,
        out: &mut crate::profiler::ViewProfile,
    ) {
        let shadows = self.world.resource::<crate::pipeline::ShadowViews>();
        let maps = &self.world.resource::<crate::pipeline::ShadowMaps>().maps;
        let device = &self
            .world
            .resource::<crate::pipeline::DeviceShadowStats>()
            .views;
        out.shadow_views.clear();
        let shadow_views = shadows
            .lights
            .iter()
            .flat_map(|light| {
                let first = light.first_view as usize;
                (first..first + light.view_count as usize).map(|v| (light.light, v))
            })
            .map(|(light, v)| {
                let size = shadows.views.get(v).map_or(0, |view| view.size);
                // The GPU backend's measurements (the CPU pipeline leaves them empty), else
                // the CPU pipeline's maps (the GPU backend leaves those empty).
                if let Some(d) = device.get(v) {
                    return crate::profiler::ShadowViewProfile {
                        light,
                        size,
                        triangles: d.triangles,
                        fragments: 0,
                        fragments_passed: d.fragments_passed.unwrap_or(0),
                        projection_ns: d.prepare_ns,
                        rasterization_ns: d.pass_ns,
                        timing: d.timing,
                    };
                }
                let map = maps.get(v).filter(|_| maps.len() == shadows.views.len());
                crate::profiler::ShadowViewProfile {
                    light,
                    size,
                    triangles: map.map_or(0, |m| m.triangles),
                    fragments: map.map_or(0, |m| m.fragments),
                    fragments_passed: map.map_or(0, |m| m.fragments_passed),
                    projection_ns: 0,
                    rasterization_ns: 0,
                    timing: crate::pipeline::ShadowTiming::Workers,
                }
            });
        out.shadow_views.extend(shadow_views);
        out.camera = view.camera;
        out.target = view.target;
        out.time_ns = view.time_ns;
        out.counters = view.stats;
        out.stages = Default::default();
    }

    /// Runs the frame schedule once, on a worker thread when it can.
    fn run_schedule(&mut self) {
        let (schedule, world) = (&mut self.schedule, &mut self.world);
        if self.execution == SystemExecution::Sequential && world.storages().non_sends.is_empty() {
            let pool = world.resource::<WorkerPool>().clone();
            pool.run_on_worker(|| schedule.run(world));
        } else {
            schedule.run(world);
        }
    }

    /// The active cameras with a texture target, in the order they render.
    fn offscreen_views(&mut self) -> Vec<(Entity, Handle<Texture>)> {
        let mut views: Vec<_> = self
            .cameras
            .iter(&self.world)
            .filter_map(|(entity, camera)| match camera.target {
                crate::CameraTarget::Texture(t) if camera.active => Some((camera.order, entity, t)),
                _ => None,
            })
            .collect();
        views.sort_by_key(|&(order, entity, _)| (order, entity));
        views.into_iter().map(|(_, e, t)| (e, t)).collect()
    }

    /// The last rendered frame.
    pub fn frame(&self) -> &Frame {
        self.world.resource::<Frame>()
    }

    /// The profile over the recorded frames (the last `ProfileHistory::capacity`):
    /// per-system, per-stage and frame statistics and the reports.
    pub fn profile(&self) -> ProfileSummary<'_> {
        let systems = self.world.resource::<Profiler>().systems();
        ProfileSummary::new(self.world.resource::<ProfileHistory>(), systems)
    }

    /// Turns the profiler on (the default) or off.
    pub fn set_profiling(&mut self, enabled: bool) {
        self.world.resource::<Profiler>().set_enabled(enabled);
    }

    /// Keeps the last `frames` frames' profiles (default 240) and forgets the current ones.
    pub fn set_profile_capacity(&mut self, frames: usize) {
        self.world
            .insert_resource(ProfileHistory::with_capacity(frames));
    }

    /// The views of the last rendered frame (each camera's pass: its counters and time),
    /// in the order they rendered; their counters add up to [`App::stats`].
    pub fn view_stats(&self) -> &[crate::pipeline::ViewStats] {
        &self.world.resource::<crate::pipeline::FrameViews>().0
    }

    /// The counters of the last rendered frame, over all its views.
    pub fn stats(&self) -> RenderStats {
        *self.world.resource::<RenderStats>()
    }
}

/// Sends tracing spans (one per system and per worker task) to Tracy, once per process,
/// unless the application installed its own global subscriber.
#[cfg(feature = "tracy")]
fn install_tracy() {
    use tracing_subscriber::layer::SubscriberExt;
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let subscriber = tracing_subscriber::registry().with(tracing_tracy::TracyLayer::default());
        let _ = tracing::subscriber::set_global_default(subscriber);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::thread::ThreadId;

    /// The threads a system ran on, one entry per frame.
    #[derive(Resource, Default)]
    struct RanOn(Vec<ThreadId>);

    /// A resource that must stay on the thread that inserted it.
    struct ThreadBound(std::rc::Rc<u32>);

    fn record_thread(mut ran: ResMut<RanOn>) {
        ran.0.push(std::thread::current().id());
    }

    fn read_thread_bound(bound: NonSend<ThreadBound>, mut ran: ResMut<RanOn>) {
        assert_eq!(*bound.0, 7);
        ran.0.push(std::thread::current().id());
    }

    #[test]
    fn with_non_send_data_sequential_systems_run_on_the_rendering_thread() {
        let mut app = App::new(8, 8).unwrap();
        app.world_mut().init_resource::<RanOn>();
        app.world_mut()
            .insert_non_send(ThreadBound(std::rc::Rc::new(7)));
        app.add_systems(Stage::Modeling, record_thread);
        app.add_systems(Stage::Output, read_thread_bound);
        app.render().unwrap();
        let here = std::thread::current().id();
        assert_eq!(app.world().resource::<RanOn>().0, vec![here, here]);
    }

    #[test]
    fn sequential_systems_run_on_a_worker_without_non_send_data() {
        #[derive(Resource, Default)]
        struct Workers(Vec<Option<String>>);
        fn record_worker(mut seen: ResMut<Workers>) {
            seen.0
                .push(std::thread::current().name().map(str::to_owned));
        }
        let mut app = App::new(8, 8).unwrap();
        app.set_threads(2).unwrap();
        app.world_mut().init_resource::<Workers>();
        app.add_systems(Stage::Modeling, record_worker);
        app.add_systems(Stage::Output, record_worker);
        app.render().unwrap();
        let seen = &app.world().resource::<Workers>().0;
        assert_eq!(seen.len(), 2);
        for name in seen {
            let name = name.as_deref().unwrap_or("");
            assert!(name.starts_with("limner-worker-"), "ran on {name:?}");
        }
        // Rayon's global pool when no thread count was set.
        let mut app = App::new(8, 8).unwrap();
        app.world_mut().init_resource::<RanOn>();
        app.add_systems(Stage::Modeling, |mut ran: ResMut<RanOn>| {
            assert!(rayon::current_thread_index().is_some());
            ran.0.push(std::thread::current().id());
        });
        app.render().unwrap();
        assert_eq!(app.world().resource::<RanOn>().0.len(), 1);
    }

    #[test]
    fn parallel_systems_run_every_frame() {
        let mut app = App::new(8, 8).unwrap();
        app.set_system_execution(SystemExecution::Parallel);
        app.world_mut().init_resource::<RanOn>();
        app.add_systems(Stage::Modeling, record_thread);
        app.add_systems(Stage::Output, record_thread);
        app.render().unwrap();
        app.render().unwrap();
        assert_eq!(app.world().resource::<RanOn>().0.len(), 4);
        // And back: every system on one thread again.
        app.set_system_execution(SystemExecution::Sequential);
        app.world_mut().resource_mut::<RanOn>().0.clear();
        app.render().unwrap();
        let ran = &app.world().resource::<RanOn>().0;
        assert_eq!(ran.len(), 2);
        assert_eq!(ran[0], ran[1]);
    }
}
