//! The frame profiler: the wall time of every system of the schedule, every frame, with a
//! per-stage rollup and the frame total, kept in a bounded ring of frames; plus the time
//! each worker thread spends in the parallel stages.
//!
//! Every system added through `App::add_systems` / `add_builtin_systems` is wrapped in a
//! [`timed`] adapter that reads the clock before and after it runs (two `Instant::now`
//! calls and three relaxed atomic stores per system and frame). Parallel stages record their
//! work items with [`Profiler::task`] (and [`Profiler::shadow_task`] for a shadow view's).
//!
//! A frame renders one pass per view (texture-target cameras, then the frame's): after each
//! pass `App::render` calls [`Profiler::end_pass`], which moves the pass's system timings
//! out of the slots, so a frame's [`FrameProfile`] holds every pass's systems, each sample
//! tagged with its pass, and per view its [`ViewProfile`] (time, counters, shadow views).

pub mod plot;
pub mod report;
pub mod summary;
pub mod timed;

use crate::pipeline::RenderStats;
use crate::stage::Stage;
use bevy_ecs::prelude::*;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

pub use summary::{ProfileSummary, Summary};
pub use timed::{Chained, StageSystems, StageSystemsExt};

/// A system the profiler knows: its full name, short name and stage.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SystemInfo {
    /// Full path, e.g. `limner_systems::shading::shade_pixels`.
    pub name: String,
    /// Last path segment, e.g. `shade_pixels`.
    pub short_name: String,
    /// The stage it belongs to.
    pub stage: Stage,
}

impl SystemInfo {
    /// Whether `query` names this system: its full name, its short name, a `::`-suffix of
    /// the full name, or one of its path segments (so `"shading"` finds `shading::shade_pixels`).
    pub fn matches(&self, query: &str) -> bool {
        self.name == query
            || self.short_name == query
            || self.name.ends_with(&format!("::{query}"))
            || self.name.split("::").any(|segment| segment == query)
    }
}

/// Where one timed system writes its last run: nanoseconds since the profiler's epoch
/// (0 = did not run this frame) and the thread it ran on.
#[derive(Debug, Default)]
struct Slot {
    start: AtomicU64,
    end: AtomicU64,
    thread: AtomicU32,
}

/// One system's run in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SystemSample {
    /// Index into the profiler's systems.
    pub system: u32,
    /// Start, nanoseconds since the profiler's epoch.
    pub start_ns: u64,
    /// Wall time in nanoseconds.
    pub duration_ns: u64,
    /// The thread it ran on (see [`thread_name`]).
    pub thread: u32,
    /// The view pass it ran in (index into [`FrameProfile::views`]).
    pub view: u32,
}

/// One work item of a parallel stage (a band of rows, a chunk of pixels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskSample {
    /// The stage the work belongs to.
    pub stage: Stage,
    /// Start, nanoseconds since the profiler's epoch.
    pub start_ns: u64,
    /// Wall time in nanoseconds.
    pub duration_ns: u64,
    /// The worker thread (see [`thread_name`]).
    pub thread: u32,
    /// The view pass it ran in (index into [`FrameProfile::views`]).
    pub view: u32,
    /// The shadow view it worked for (index into that pass's `ShadowViews::views`), if any.
    pub shadow_view: Option<u32>,
}

/// One view's pass in a frame: a camera's, into a texture or the frame.
#[derive(Debug, PartialEq)]
pub struct ViewProfile {
    /// The camera (`None`: no valid camera this pass).
    pub camera: Option<Entity>,
    /// Where its picture went.
    pub target: crate::camera::CameraTarget,
    /// Wall time of the pass, in nanoseconds.
    pub time_ns: u64,
    /// The pass's counters (the first pass also counts Modeling and Transform's).
    pub counters: RenderStats,
    /// Its stages' wall times, indexed like [`Stage::ALL`].
    pub stages: [StageSample; 8],
    /// The shadow views it rendered (depth only), in `ShadowViews` order.
    pub shadow_views: Vec<ShadowViewProfile>,
}

/// One shadow view (a cascade, a spot map or a cube face) in a pass.
///
/// On the CPU pipeline the counts are the rasterizer's and the times the workers' busy time
/// on the view's tasks ([`Profiler::shadow_task`]). On the GPU backend (`timing` says which
/// clock): `triangles` are the casters' mesh triangles drawn, `fragments_passed` an
/// occlusion query's count, `fragments` 0 (a device does not count fragments that fail the
/// depth test), `projection_ns` the CPU time preparing the casters' instances and
/// `rasterization_ns` the depth pass (vertex and depth work) timed by the device's
/// timestamps, or, without timestamp queries, the CPU time recording it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowViewProfile {
    /// The shadow-casting light.
    pub light: Entity,
    /// Texels per side of its map.
    pub size: u32,
    /// Caster triangles rasterized into the map (CPU: after clipping; GPU: drawn).
    pub triangles: u64,
    /// Texels that reached the depth test (CPU pipeline only).
    pub fragments: u64,
    /// Of those, the ones that passed it and were written (both backends).
    pub fragments_passed: u64,
    /// Busy time of the workers projecting its casters, nanoseconds (GPU: preparing them).
    pub projection_ns: u64,
    /// Busy time of the workers rasterizing its map, nanoseconds (GPU: its depth pass).
    pub rasterization_ns: u64,
    /// How the two times were measured.
    pub timing: crate::pipeline::ShadowTiming,
}

/// A stage's share of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StageSample {
    /// From the first of its systems starting to the last one ending, in nanoseconds.
    pub span_ns: u64,
    /// Sum of its systems' wall times (larger than the span when they ran in parallel).
    pub busy_ns: u64,
    /// Start of the span, nanoseconds since the epoch (0 when no system ran).
    pub start_ns: u64,
}

/// Everything recorded for one frame.
#[derive(Debug, PartialEq)]
pub struct FrameProfile {
    /// Frame number (`Time::frame` when it ran).
    pub frame: u64,
    /// Start of the frame, nanoseconds since the epoch.
    pub start_ns: u64,
    /// Wall time of the whole schedule run, nanoseconds.
    pub total_ns: u64,
    /// Every system that ran, in schedule order.
    pub systems: Vec<SystemSample>,
    /// Per-stage rollup, indexed like [`Stage::ALL`]: summed over the view passes.
    pub stages: [StageSample; 8],
    /// The view passes, in the order they ran (the frame's camera last).
    pub views: Vec<ViewProfile>,
    /// Work items of the parallel stages.
    pub tasks: Vec<TaskSample>,
    /// The stages' counters for this frame.
    pub counters: RenderStats,
}

impl Default for ViewProfile {
    /// A pass with no camera, drawing into the frame, nothing measured yet.
    fn default() -> Self {
        Self {
            camera: None,
            target: crate::camera::CameraTarget::Frame,
            time_ns: 0,
            counters: RenderStats::default(),
            stages: Default::default(),
            shadow_views: Vec::new(),
        }
    }
}

// `clone_from` field by field, reusing the vectors' memory: the App copies each frame's
// profile into `FrameStats` this way, with no allocation once the vectors are large enough.
impl Clone for ViewProfile {
    fn clone(&self) -> Self {
        Self {
            camera: self.camera,
            target: self.target,
            time_ns: self.time_ns,
            counters: self.counters,
            stages: self.stages,
            shadow_views: self.shadow_views.clone(),
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.camera = source.camera;
        self.target = source.target;
        self.time_ns = source.time_ns;
        self.counters = source.counters;
        self.stages = source.stages;
        self.shadow_views.clone_from(&source.shadow_views);
    }
}

impl Clone for FrameProfile {
    fn clone(&self) -> Self {
        Self {
            frame: self.frame,
            start_ns: self.start_ns,
            total_ns: self.total_ns,
            systems: self.systems.clone(),
            stages: self.stages,
            views: self.views.clone(),
            tasks: self.tasks.clone(),
            counters: self.counters,
        }
    }

    fn clone_from(&mut self, source: &Self) {
        self.frame = source.frame;
        self.start_ns = source.start_ns;
        self.total_ns = source.total_ns;
        self.systems.clone_from(&source.systems);
        self.stages = source.stages;
        self.views.clone_from(&source.views);
        self.tasks.clone_from(&source.tasks);
        self.counters = source.counters;
    }
}

impl FrameProfile {
    /// Frame wall time.
    pub fn total(&self) -> Duration {
        Duration::from_nanos(self.total_ns)
    }

    /// A stage's wall time (its span).
    pub fn stage(&self, stage: Stage) -> Duration {
        Duration::from_nanos(self.stages[stage as usize].span_ns)
    }

    /// Busy time per worker thread in `stage`: `(thread, nanoseconds)`, by thread.
    pub fn worker_busy(&self, stage: Stage) -> Vec<(u32, u64)> {
        let mut busy: Vec<(u32, u64)> = Vec::new();
        for t in self.tasks.iter().filter(|t| t.stage == stage) {
            match busy.iter_mut().find(|(thread, _)| *thread == t.thread) {
                Some((_, ns)) => *ns += t.duration_ns,
                None => busy.push((t.thread, t.duration_ns)),
            }
        }
        busy.sort_unstable();
        busy
    }
}

struct Shared {
    epoch: Instant,
    enabled: AtomicBool,
    systems: Mutex<Vec<(SystemInfo, Arc<Slot>)>>,
    tasks: Mutex<Vec<TaskSample>>,
    /// System timings of the frame's finished passes.
    passes: Mutex<Vec<SystemSample>>,
    /// The pass now running.
    pass: AtomicU32,
    /// A profile the App is done with ([`Profiler::recycle`]): the next frame's vectors are
    /// its vectors, so that profiling allocates nothing per frame in steady state.
    spare: Mutex<Option<FrameProfile>>,
    /// Per pass and stage, the end of its last system (scratch of `end_frame`).
    ends: Mutex<Vec<[u64; 8]>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Handle to the profiler, shared by the App, the timed systems and the stages (a resource).
#[derive(Resource, Clone)]
pub struct Profiler(Arc<Shared>);

impl Default for Profiler {
    fn default() -> Self {
        Self(Arc::new(Shared {
            epoch: Instant::now(),
            enabled: AtomicBool::new(true),
            systems: Mutex::new(Vec::new()),
            tasks: Mutex::new(Vec::new()),
            passes: Mutex::new(Vec::new()),
            pass: AtomicU32::new(0),
            spare: Mutex::new(None),
            ends: Mutex::new(Vec::new()),
        }))
    }
}

impl std::fmt::Debug for Profiler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Profiler")
            .field("enabled", &self.enabled())
            .finish()
    }
}

impl Profiler {
    /// Whether timing is on.
    pub fn enabled(&self) -> bool {
        self.0.enabled.load(Ordering::Relaxed)
    }

    /// Turns timing on or off (off: the timed adapters and task guards do nothing).
    pub fn set_enabled(&self, enabled: bool) {
        self.0.enabled.store(enabled, Ordering::Relaxed);
    }

    fn now_ns(&self) -> u64 {
        // +1 keeps 0 free to mean "did not run".
        self.0.epoch.elapsed().as_nanos() as u64 + 1
    }

    /// Registers a system and returns the slot its timings go to.
    fn register(&self, info: SystemInfo) -> Arc<Slot> {
        let slot = Arc::new(Slot::default());
        lock(&self.0.systems).push((info, slot.clone()));
        slot
    }

    /// The registered systems, in registration order.
    pub fn systems(&self) -> Vec<SystemInfo> {
        lock(&self.0.systems)
            .iter()
            .map(|(info, _)| info.clone())
            .collect()
    }

    /// Starts timing a work item of a parallel stage; it is recorded when the guard drops.
    #[inline]
    pub fn task(&self, stage: Stage) -> TaskGuard<'_> {
        self.guard(stage, None)
    }

    /// Starts timing a work item done for shadow view `view` (an index into the pass's
    /// `ShadowViews::views`), so the profile shows each shadow view's cost.
    #[inline]
    pub fn shadow_task(&self, stage: Stage, view: u32) -> TaskGuard<'_> {
        self.guard(stage, Some(view))
    }

    #[inline]
    fn guard(&self, stage: Stage, shadow_view: Option<u32>) -> TaskGuard<'_> {
        let start = if self.enabled() { self.now_ns() } else { 0 };
        TaskGuard {
            profiler: self,
            stage,
            shadow_view,
            start,
            _span: tracing::trace_span!("task", stage = stage.name()).entered(),
        }
    }

    /// Clears the previous frame's timings (called by `App::render` before the schedule).
    pub fn begin_frame(&self) -> u64 {
        for (_, slot) in lock(&self.0.systems).iter() {
            slot.start.store(0, Ordering::Relaxed);
        }
        lock(&self.0.tasks).clear();
        lock(&self.0.passes).clear();
        self.0.pass.store(0, Ordering::Relaxed);
        self.now_ns()
    }

    /// Ends a view pass (called by `App::render` after each): its systems' timings move out
    /// of the slots, tagged with the pass, and the next pass begins.
    pub fn end_pass(&self) {
        let pass = self.0.pass.load(Ordering::Relaxed);
        let mut passes = lock(&self.0.passes);
        for (index, (_, slot)) in lock(&self.0.systems).iter().enumerate() {
            let start = slot.start.swap(0, Ordering::Relaxed);
            if start == 0 {
                continue;
            }
            let end = slot.end.load(Ordering::Relaxed).max(start);
            passes.push(SystemSample {
                system: index as u32,
                start_ns: start,
                duration_ns: end - start,
                thread: slot.thread.load(Ordering::Relaxed),
                view: pass,
            });
        }
        self.0.pass.store(pass + 1, Ordering::Relaxed);
    }

    /// Hands back a profile nobody needs any more (the one [`ProfileHistory`] dropped): the
    /// next frames' profiles are built in its vectors.
    pub fn recycle(&self, profile: FrameProfile) {
        *lock(&self.0.spare) = Some(profile);
    }

    /// The spare profile's view list (see [`Profiler::recycle`]), for the App to describe
    /// the next frame's passes in: its entries keep their shadow-view vectors, to be
    /// overwritten in place.
    pub fn take_views(&self) -> Vec<ViewProfile> {
        lock(&self.0.spare)
            .as_mut()
            .map(|p| std::mem::take(&mut p.views))
            .unwrap_or_default()
    }

    /// Collects the frame's timings (called by `App::render` after the last pass; a pass
    /// not ended by [`end_pass`](Self::end_pass) is ended here). `views` are the passes'
    /// descriptions; their stage times and shadow views' times are filled in here.
    pub fn end_frame(
        &self,
        frame: u64,
        start_ns: u64,
        counters: RenderStats,
        mut views: Vec<ViewProfile>,
    ) -> FrameProfile {
        if lock(&self.0.systems)
            .iter()
            .any(|(_, slot)| slot.start.load(Ordering::Relaxed) != 0)
        {
            self.end_pass();
        }
        let end_ns = self.now_ns();
        // The frame's samples move out, the spare's emptied vectors take their place.
        let spare = lock(&self.0.spare).take();
        let (mut systems, mut tasks) =
            spare.map_or_else(Default::default, |p| (p.systems, p.tasks));
        systems.clear();
        tasks.clear();
        std::mem::swap(&mut systems, &mut *lock(&self.0.passes));
        std::mem::swap(&mut tasks, &mut *lock(&self.0.tasks));
        // Unique keys: an unstable sort gives the stable one's order, without its buffer.
        systems.sort_unstable_by_key(|s| (s.start_ns, s.system, s.view));
        let infos = lock(&self.0.systems);
        let stage_of = |s: &SystemSample| infos[s.system as usize].0.stage as usize;
        // Per pass and stage: the span of its systems; a frame's stage is the sum.
        let passes = systems.iter().map(|s| s.view + 1).max().unwrap_or(0) as usize;
        views.resize_with(passes.max(views.len()), ViewProfile::default);
        let mut ends = lock(&self.0.ends);
        ends.clear();
        ends.resize(views.len(), [0u64; 8]);
        for s in &systems {
            let (view, stage) = (s.view as usize, stage_of(s));
            let sample = &mut views[view].stages[stage];
            sample.start_ns = match sample.start_ns {
                0 => s.start_ns,
                t => t.min(s.start_ns),
            };
            sample.busy_ns += s.duration_ns;
            ends[view][stage] = ends[view][stage].max(s.start_ns + s.duration_ns);
        }
        drop(infos);
        let mut stages = [StageSample::default(); 8];
        for (view, ends) in views.iter_mut().zip(ends.iter()) {
            for ((sample, end), total) in view.stages.iter_mut().zip(ends).zip(&mut stages) {
                if sample.start_ns == 0 {
                    continue;
                }
                sample.span_ns = end - sample.start_ns;
                total.span_ns += sample.span_ns;
                total.busy_ns += sample.busy_ns;
                if total.start_ns == 0 {
                    total.start_ns = sample.start_ns;
                }
            }
        }
        drop(ends);
        for t in &tasks {
            let Some(shadow) = t.shadow_view else {
                continue;
            };
            let Some(s) = views
                .get_mut(t.view as usize)
                .and_then(|v| v.shadow_views.get_mut(shadow as usize))
            else {
                continue;
            };
            match t.stage {
                Stage::Projection => s.projection_ns += t.duration_ns,
                _ => s.rasterization_ns += t.duration_ns,
            }
        }
        FrameProfile {
            frame,
            start_ns,
            total_ns: end_ns - start_ns,
            systems,
            stages,
            views,
            tasks,
            counters,
        }
    }
}

/// Records a work item's time when dropped (see [`Profiler::task`]).
pub struct TaskGuard<'a> {
    profiler: &'a Profiler,
    stage: Stage,
    shadow_view: Option<u32>,
    start: u64,
    _span: tracing::span::EnteredSpan,
}

impl Drop for TaskGuard<'_> {
    fn drop(&mut self) {
        if self.start == 0 {
            return;
        }
        let end = self.profiler.now_ns();
        lock(&self.profiler.0.tasks).push(TaskSample {
            stage: self.stage,
            start_ns: self.start,
            duration_ns: end - self.start,
            thread: current_thread(),
            view: self.profiler.0.pass.load(Ordering::Relaxed),
            shadow_view: self.shadow_view,
        });
    }
}

/// The last `capacity` frames' profiles, oldest first.
#[derive(Resource, Debug, Clone)]
pub struct ProfileHistory {
    frames: VecDeque<FrameProfile>,
    capacity: usize,
}

impl Default for ProfileHistory {
    fn default() -> Self {
        Self::with_capacity(240)
    }
}

impl ProfileHistory {
    /// A ring keeping the last `capacity` frames (at least 1).
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            frames: VecDeque::with_capacity(capacity.max(1)),
            capacity: capacity.max(1),
        }
    }

    /// Appends a frame; returns the oldest when it had to make room.
    pub fn push(&mut self, frame: FrameProfile) -> Option<FrameProfile> {
        let dropped = match self.frames.len() == self.capacity {
            true => self.frames.pop_front(),
            false => None,
        };
        self.frames.push_back(frame);
        dropped
    }

    /// The recorded frames, oldest first.
    pub fn frames(&self) -> impl ExactSizeIterator<Item = &FrameProfile> + DoubleEndedIterator {
        self.frames.iter()
    }

    /// The most recent frame.
    pub fn last(&self) -> Option<&FrameProfile> {
        self.frames.back()
    }

    /// Forgets all frames.
    pub fn clear(&mut self) {
        self.frames.clear();
    }

    /// How many frames are kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
}

/// The last frame's profile and counters, for systems and tests (`None` before the first frame).
#[derive(Resource, Debug, Clone, Default)]
pub struct FrameStats(pub Option<FrameProfile>);

static NEXT_THREAD: AtomicU32 = AtomicU32::new(0);
static THREAD_NAMES: Mutex<Vec<String>> = Mutex::new(Vec::new());

thread_local! {
    static THREAD_ID: u32 = {
        let id = NEXT_THREAD.fetch_add(1, Ordering::Relaxed);
        let name = match (std::thread::current().name(), rayon::current_thread_index()) {
            (Some(name), _) => name.to_string(),
            (None, Some(i)) => format!("rayon-worker-{i}"),
            (None, None) => format!("thread-{id}"),
        };
        let mut names = lock(&THREAD_NAMES);
        if names.len() <= id as usize {
            names.resize(id as usize + 1, String::new());
        }
        names[id as usize] = name;
        id
    };
}

/// A small, stable id for the calling thread (assigned on first use).
pub fn current_thread() -> u32 {
    THREAD_ID.with(|id| *id)
}

/// The name of a thread id from [`current_thread`].
pub fn thread_name(id: u32) -> String {
    lock(&THREAD_NAMES)
        .get(id as usize)
        .cloned()
        .unwrap_or_else(|| format!("thread-{id}"))
}
