//! # cushion-stream
//!
//! Live particle state of a running Cushion simulation, published zero-copy over iceoryx2
//! shared memory to other local processes (a live plot, a probe monitor, a Python notebook).
//! The kernel knows nothing of it; the `cushion` host publishes with `--publish NAME`.
//!
//! ## Services (for a stream called `NAME`)
//! - `NAME/frames`: publish–subscribe, payload `[f64]`, user header [`FrameHeader`]: one
//!   sample per published step, the particle arrays back to back ([`FrameLayout`]).
//! - `NAME/probes`: publish–subscribe, payload `[f64]` = `[t, probe values…]`, user header
//!   [`ProbeHeader`] (with the probe names): every step.
//! - `NAME/frames` is also an event service: the publisher notifies after each frame, so a
//!   subscriber waits in the kernel instead of polling.
//!
//! ## Loss policy
//! The solver never waits for a subscriber. Each subscriber has a queue of
//! [`SUBSCRIBER_BUFFER`] frames; when it falls behind, its oldest unread frame is replaced by
//! the newest (iceoryx2's safe overflow). A subscriber detects what it lost by the gaps in
//! [`FrameHeader::frame`]; the publisher counts the frames no subscriber received.
//!
//! ## Layout (version [`LAYOUT_VERSION`])
//! All types are `#[repr(C)]`, self-contained (no pointers) and checked by the subscriber
//! ([`FrameHeader::check`]) before use. Positions and velocities are padded to 3 components.

use core::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;

/// Version of the frame layout; a subscriber refuses any other.
pub const LAYOUT_VERSION: u32 = 1;
/// Most phases a header counts particles for.
pub const MAX_PHASES: usize = 4;
/// Frames a subscriber's queue holds before the oldest is replaced.
pub const SUBSCRIBER_BUFFER: usize = 4;
/// Most subscribers per stream.
pub const MAX_SUBSCRIBERS: usize = 8;
/// Bytes of probe names in a [`ProbeHeader`].
pub const NAMES_BYTES: usize = 512;

/// [`FrameHeader::flags`]: the run ended after this frame.
pub const FLAG_LAST: u32 = 1;
/// [`FrameHeader::flags`]: the run failed at this step.
pub const FLAG_FAILED: u32 = 2;

/// The header of one particle frame.
#[derive(Debug, Default, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("CushionFrameHeader")]
#[repr(C)]
pub struct FrameHeader {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Spatial dimension of the simulation (1 or 2).
    pub dimension: u32,
    /// Frame counter, 0, 1, 2, … over the published frames: a gap is a lost frame.
    pub frame: u64,
    /// Time step number.
    pub step: u64,
    /// Simulated time at the end of the step (s).
    pub time: f64,
    /// The step's Δt (s).
    pub dt: f64,
    /// The last pressure solve's relative residual.
    pub residual: f64,
    /// Particles in the frame.
    pub particles: u32,
    /// Phases in use.
    pub phases: u32,
    /// Particles per phase.
    pub per_phase: [u32; MAX_PHASES],
    /// The last pressure solve's iterations.
    pub solver_iterations: u32,
    /// [`FLAG_LAST`], [`FLAG_FAILED`].
    pub flags: u32,
    /// Wall-clock time of sending (ns since the Unix epoch; for latency measurements).
    pub sent_ns: u64,
}

impl FrameHeader {
    /// Check a received header against the payload it came with.
    pub fn check(&self, payload_len: usize) -> Result<FrameLayout, StreamError> {
        if self.layout_version != LAYOUT_VERSION {
            return Err(StreamError::Layout(format!(
                "frame layout version {} (this subscriber reads {LAYOUT_VERSION})",
                self.layout_version
            )));
        }
        let layout = FrameLayout::new(self.particles as usize);
        if payload_len != layout.len() {
            return Err(StreamError::Layout(format!(
                "payload of {payload_len} values for {} particles (expected {})",
                self.particles,
                layout.len()
            )));
        }
        let counted: u64 = self.per_phase.iter().map(|&n| u64::from(n)).sum();
        if counted != u64::from(self.particles) || self.phases as usize > MAX_PHASES {
            return Err(StreamError::Layout(format!(
                "per-phase counts {:?} do not add up to {} particles",
                self.per_phase, self.particles
            )));
        }
        Ok(layout)
    }
}

/// Where each particle array lies in a frame's `[f64]` payload, for `n` particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameLayout {
    /// Particles.
    pub n: usize,
}

impl FrameLayout {
    /// The layout for `n` particles.
    pub const fn new(n: usize) -> Self {
        Self { n }
    }
    /// Values in the payload: `10 n`.
    pub const fn len(&self) -> usize {
        10 * self.n
    }
    /// Whether it holds no particle.
    pub const fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// Positions (m), `x y z` per particle: `[0, 3n)`.
    pub const fn position(&self) -> core::ops::Range<usize> {
        0..3 * self.n
    }
    /// Velocities (m/s), `vx vy vz` per particle: `[3n, 6n)`.
    pub const fn velocity(&self) -> core::ops::Range<usize> {
        3 * self.n..6 * self.n
    }
    /// Gauge pressure (Pa): `[6n, 7n)`.
    pub const fn pressure(&self) -> core::ops::Range<usize> {
        6 * self.n..7 * self.n
    }
    /// Phase index (as a float): `[7n, 8n)`.
    pub const fn phase(&self) -> core::ops::Range<usize> {
        7 * self.n..8 * self.n
    }
    /// Free-surface flag (0 or 1): `[8n, 9n)`.
    pub const fn free_surface(&self) -> core::ops::Range<usize> {
        8 * self.n..9 * self.n
    }
    /// Mass (kg per m of depth in 2D): `[9n, 10n)`.
    pub const fn mass(&self) -> core::ops::Range<usize> {
        9 * self.n..10 * self.n
    }
}

/// The header of a probe sample: the names of the values.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("CushionProbeHeader")]
#[repr(C)]
pub struct ProbeHeader {
    /// [`LAYOUT_VERSION`].
    pub layout_version: u32,
    /// Probe values (the payload holds `1 + count` values: `t` first).
    pub count: u32,
    /// Time step number.
    pub step: u64,
    /// The probe names, comma-separated, UTF-8, zero-padded.
    pub names: [u8; NAMES_BYTES],
}

impl Default for ProbeHeader {
    fn default() -> Self {
        Self {
            layout_version: LAYOUT_VERSION,
            count: 0,
            step: 0,
            names: [0; NAMES_BYTES],
        }
    }
}

impl ProbeHeader {
    /// The probe names.
    pub fn names(&self) -> Vec<String> {
        let end = self
            .names
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(NAMES_BYTES);
        String::from_utf8_lossy(&self.names[..end])
            .split(',')
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect()
    }
}

/// What went wrong with a stream, with what to do about it.
#[derive(Debug)]
pub enum StreamError {
    /// The service name is not valid.
    Name(String),
    /// Another process already publishes under this name.
    AlreadyPublished(String),
    /// iceoryx2 refused (the message says what).
    Ipc(String),
    /// A received frame does not match the layout.
    Layout(String),
}

impl core::fmt::Display for StreamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StreamError::Name(s) => write!(f, "bad stream name: {s}"),
            StreamError::AlreadyPublished(s) => write!(
                f,
                "stream `{s}` already has a publisher (another `cushion run --publish {s}`?); choose another name"
            ),
            StreamError::Ipc(s) => write!(f, "shared-memory stream: {s}"),
            StreamError::Layout(s) => write!(f, "frame rejected: {s}"),
        }
    }
}

impl std::error::Error for StreamError {}

fn ipc(what: &str) -> impl Fn(&dyn core::fmt::Debug) -> StreamError + '_ {
    move |e| StreamError::Ipc(format!("{what}: {e:?}"))
}

fn opening(stream: &str, part: &str, e: &dyn core::fmt::Debug) -> StreamError {
    let text = format!("{e:?}");
    if text.contains("IncompatibleTypes") || text.contains("IncompatibleOverflowBehavior") {
        StreamError::Ipc(format!(
            "stream `{stream}/{part}` exists with another frame layout or settings (a publisher or subscriber built from another Cushion version?): {text}"
        ))
    } else {
        StreamError::Ipc(format!("opening `{stream}/{part}`: {text}"))
    }
}

fn service_name(stream: &str, part: &str) -> Result<ServiceName, StreamError> {
    format!("{stream}/{part}")
        .as_str()
        .try_into()
        .map_err(|e| StreamError::Name(format!("`{stream}`: {e:?}")))
}

type Frames = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    ipc::Service,
    [f64],
    FrameHeader,
>;
type Probes = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    ipc::Service,
    [f64],
    ProbeHeader,
>;

fn open_frames(node: &Node<ipc::Service>, stream: &str) -> Result<Frames, StreamError> {
    node.service_builder(&service_name(stream, "frames")?)
        .publish_subscribe::<[f64]>()
        .user_header::<FrameHeader>()
        .history_size(0)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .max_publishers(1)
        .max_subscribers(MAX_SUBSCRIBERS)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| opening(stream, "frames", &e))
}

fn open_probes(node: &Node<ipc::Service>, stream: &str) -> Result<Probes, StreamError> {
    node.service_builder(&service_name(stream, "probes")?)
        .publish_subscribe::<[f64]>()
        .user_header::<ProbeHeader>()
        .history_size(0)
        .subscriber_max_buffer_size(64)
        .max_publishers(1)
        .max_subscribers(MAX_SUBSCRIBERS)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| opening(stream, "probes", &e))
}

/// The node and services of one stream, as both sides open them.
struct Opened {
    node: Node<ipc::Service>,
    frames: Frames,
    probes: Probes,
    event: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
}

fn open(stream: &str) -> Result<Opened, StreamError> {
    quiet();
    let node = NodeBuilder::new()
        .create::<ipc::Service>()
        .map_err(|e| ipc("creating the node")(&e))?;
    let frames = open_frames(&node, stream)?;
    let probes = open_probes(&node, stream)?;
    let event = node
        .service_builder(&service_name(stream, "frames")?)
        .event()
        .open_or_create()
        .map_err(|e| ipc("opening the event service")(&e))?;
    Ok(Opened {
        node,
        frames,
        probes,
        event,
    })
}

/// Counts of a publisher.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct PublishStats {
    /// Frames published.
    pub frames: u64,
    /// Frames that reached no subscriber (none attached). Frames a subscriber attached but too
    /// slow loses are counted by that subscriber (see the loss policy).
    pub unreceived: u64,
}

/// The publishing side: one per run.
pub struct Publisher {
    // The node owns the ports; it lives as long as the publisher.
    _node: Node<ipc::Service>,
    frames: IoxPublisher<ipc::Service, [f64], FrameHeader>,
    probes: IoxPublisher<ipc::Service, [f64], ProbeHeader>,
    notifier: Notifier<ipc::Service>,
    probe_header: ProbeHeader,
    stats: PublishStats,
    // Keep the services open for the publisher's lifetime.
    _services: (Frames, Probes),
}

impl Publisher {
    /// Publish under `stream` frames of up to `particles` particles and `probe_names.len()`
    /// probe values.
    pub fn new(
        stream: &str,
        particles: usize,
        probe_names: &[String],
    ) -> Result<Self, StreamError> {
        let Opened {
            node,
            frames: frames_service,
            probes: probes_service,
            event,
        } = open(stream)?;
        let busy = |e: &dyn core::fmt::Debug| {
            let text = format!("{e:?}");
            if text.contains("ExceedsMaxSupportedPublishers") {
                StreamError::AlreadyPublished(stream.to_string())
            } else {
                StreamError::Ipc(format!("creating the publisher: {text}"))
            }
        };
        let frames = frames_service
            .publisher_builder()
            .initial_max_slice_len(FrameLayout::new(particles).len().max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| busy(&e))?;
        let probes = probes_service
            .publisher_builder()
            .initial_max_slice_len(probe_names.len() + 1)
            .create()
            .map_err(|e| busy(&e))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| ipc("creating the notifier")(&e))?;
        let mut probe_header = ProbeHeader {
            count: probe_names.len() as u32,
            ..ProbeHeader::default()
        };
        let joined = probe_names.join(",");
        let bytes = &joined.as_bytes()[..joined.len().min(NAMES_BYTES)];
        probe_header.names[..bytes.len()].copy_from_slice(bytes);
        Ok(Self {
            _node: node,
            frames,
            probes,
            notifier,
            probe_header,
            stats: PublishStats::default(),
            _services: (frames_service, probes_service),
        })
    }

    /// Publish one frame: `header` (its `frame` counter and version are set here) and the
    /// payload filled by `fill` (exactly [`FrameLayout::len`] values, see [`FrameLayout`]).
    /// Never blocks on subscribers.
    pub fn frame(&mut self, mut header: FrameHeader, payload: &[f64]) -> Result<(), StreamError> {
        header.layout_version = LAYOUT_VERSION;
        header.frame = self.stats.frames;
        header.sent_ns = now_ns();
        let mut sample = self
            .frames
            .loan_slice_uninit(payload.len())
            .map_err(|e| ipc("loaning a frame")(&e))?;
        *sample.user_header_mut() = header;
        let sample = sample.write_from_slice(payload);
        let reached = sample.send().map_err(|e| ipc("sending a frame")(&e))?;
        self.stats.frames += 1;
        if reached == 0 {
            self.stats.unreceived += 1;
        }
        // Wake waiting subscribers; a failure to notify loses nothing (they also poll).
        let _ = self.notifier.notify();
        Ok(())
    }

    /// Publish the probe values of `step`: `values[0]` is t.
    pub fn probes(&mut self, step: u64, values: &[f64]) -> Result<(), StreamError> {
        let mut sample = self
            .probes
            .loan_slice_uninit(values.len())
            .map_err(|e| ipc("loaning a probe sample")(&e))?;
        let mut header = self.probe_header;
        header.step = step;
        *sample.user_header_mut() = header;
        sample
            .write_from_slice(values)
            .send()
            .map_err(|e| ipc("sending probes")(&e))?;
        Ok(())
    }

    /// Frames sent and frames no subscriber received.
    pub fn stats(&self) -> PublishStats {
        self.stats
    }
}

/// Probe values of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeValues {
    /// The probe names.
    pub names: Vec<String>,
    /// Time step number.
    pub step: u64,
    /// `[t, values…]`.
    pub values: Vec<f64>,
}

/// iceoryx2 logs warnings such as "no config file was loaded" (harmless: defaults are used);
/// show only errors unless `IOX2_LOG_LEVEL` says otherwise.
fn quiet() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// Wall-clock nanoseconds since the Unix epoch (comparable across local processes).
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The subscribing side.
pub struct Subscriber {
    node: Node<ipc::Service>,
    frames: IoxSubscriber<ipc::Service, [f64], FrameHeader>,
    probes: IoxSubscriber<ipc::Service, [f64], ProbeHeader>,
    listener: Listener<ipc::Service>,
    next_frame: Option<u64>,
    lost: u64,
    _services: (Frames, Probes),
}

/// A received frame, read in place in shared memory (no copy).
pub struct Frame {
    sample: Sample<ipc::Service, [f64], FrameHeader>,
    layout: FrameLayout,
}

impl Frame {
    /// The header.
    pub fn header(&self) -> &FrameHeader {
        self.sample.user_header()
    }
    /// The whole payload.
    pub fn payload(&self) -> &[f64] {
        self.sample.payload()
    }
    /// The layout of the payload.
    pub fn layout(&self) -> FrameLayout {
        self.layout
    }
    /// Gauge pressures (Pa).
    pub fn pressure(&self) -> &[f64] {
        &self.payload()[self.layout.pressure()]
    }
    /// Positions, 3 per particle (m).
    pub fn position(&self) -> &[f64] {
        &self.payload()[self.layout.position()]
    }
    /// Velocities, 3 per particle (m/s).
    pub fn velocity(&self) -> &[f64] {
        &self.payload()[self.layout.velocity()]
    }
    /// Phase per particle.
    pub fn phase(&self) -> &[f64] {
        &self.payload()[self.layout.phase()]
    }
    /// Mass per particle.
    pub fn mass(&self) -> &[f64] {
        &self.payload()[self.layout.mass()]
    }
}

impl Subscriber {
    /// Subscribe to `stream` (the services are created if the publisher is not up yet).
    pub fn new(stream: &str) -> Result<Self, StreamError> {
        let Opened {
            node,
            frames: frames_service,
            probes: probes_service,
            event,
        } = open(stream)?;
        let frames = frames_service
            .subscriber_builder()
            .create()
            .map_err(|e| ipc("creating the frame subscriber")(&e))?;
        let probes = probes_service
            .subscriber_builder()
            .create()
            .map_err(|e| ipc("creating the probe subscriber")(&e))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| ipc("creating the listener")(&e))?;
        Ok(Self {
            node,
            frames,
            probes,
            listener,
            next_frame: None,
            lost: 0,
            _services: (frames_service, probes_service),
        })
    }

    /// The next frame, waiting up to `timeout` for one (in the kernel, no busy loop); `None`
    /// when none came. Counts lost frames from the gaps in the frame counter.
    pub fn next_frame(&mut self, timeout: Duration) -> Result<Option<Frame>, StreamError> {
        if let Some(f) = self.try_frame()? {
            return Ok(Some(f));
        }
        self.listener
            .timed_wait(|_| {}, timeout)
            .map_err(|e| ipc("waiting for a frame")(&e))?;
        self.try_frame()
    }

    fn try_frame(&mut self) -> Result<Option<Frame>, StreamError> {
        let Some(sample) = self
            .frames
            .receive()
            .map_err(|e| ipc("receiving a frame")(&e))?
        else {
            return Ok(None);
        };
        let layout = sample.user_header().check(sample.payload().len())?;
        let k = sample.user_header().frame;
        if let Some(expected) = self.next_frame {
            self.lost += k.saturating_sub(expected);
        }
        self.next_frame = Some(k + 1);
        Ok(Some(Frame { sample, layout }))
    }

    /// The newest probe values received since the last call.
    pub fn latest_probes(&mut self) -> Result<Option<ProbeValues>, StreamError> {
        let mut last = None;
        while let Some(s) = self
            .probes
            .receive()
            .map_err(|e| ipc("receiving probes")(&e))?
        {
            last = Some(ProbeValues {
                names: s.user_header().names(),
                step: s.user_header().step,
                values: s.payload().to_vec(),
            });
        }
        Ok(last)
    }

    /// Frames lost so far (gaps in the frame counter).
    pub fn lost(&self) -> u64 {
        self.lost
    }

    /// Whether the process was asked to stop (SIGINT/SIGTERM).
    pub fn interrupted(&self) -> bool {
        self.node.wait(Duration::ZERO).is_err()
    }
}
