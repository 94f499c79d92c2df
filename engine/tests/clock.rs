//! The engine on a backend's clock: a clock that, like the simulator's, advances only while
//! something awaits it (each poll of a sleep steps it 10 ms). Timers, timeouts and trace stamps
//! follow it; pacing against wall time (`time_scale`) changes nothing the tree sees.

use std::sync::{Arc, Mutex};
use std::task::Poll;
use std::time::Duration;

use reel_engine::{ActionError, Clock, ClockKind, ClockSleep, Direction, FnAction, NodeSpec, Observer, PortSpec, PortType, Ports, Registry, RunOptions, Status, Transition};

/// Simulated time: every poll of a pending sleep steps the clock by 10 ms and asks to be polled
/// again (as `reel_sim`'s `Robot::sleep` steps the physics).
#[derive(Clone, Default)]
struct StepClock {
    now: Arc<Mutex<Duration>>,
}

const STEP: Duration = Duration::from_millis(10);

impl Clock for StepClock {
    fn now(&self) -> Duration {
        *self.now.lock().unwrap()
    }
    fn sleep_until(&self, deadline: Duration) -> ClockSleep {
        let now = self.now.clone();
        Box::pin(std::future::poll_fn(move |cx| {
            let mut now = now.lock().unwrap();
            if *now >= deadline {
                return Poll::Ready(());
            }
            *now += STEP;
            cx.waker().wake_by_ref();
            Poll::Pending
        }))
    }
    fn kind(&self) -> ClockKind {
        ClockKind::Simulated
    }
}

fn clock() -> Arc<dyn Clock> {
    Arc::new(StepClock::default())
}

/// A registry on `clock` with `move_for: {duration}`, an action that takes that long on it (a
/// robot motion on the simulator).
fn registry(clock: Arc<dyn Clock>) -> Registry {
    let mut r = Registry::default();
    r.set_clock(clock.clone());
    r.add_action(NodeSpec::action("move_for", "takes `duration` of the backend's time").port(PortSpec::typed("duration", Direction::In, PortType::Duration)), move |_| {
        let clock = clock.clone();
        Ok(Box::new(FnAction::new(move |p: Ports| {
            let clock = clock.clone();
            async move {
                let d: Duration = p.get("duration")?;
                clock.sleep(d).await;
                Ok::<_, ActionError>(Status::Success)
            }
        })))
    });
    r
}

#[derive(Clone, Default)]
struct Lines(Arc<Mutex<Vec<String>>>);

impl Observer for Lines {
    fn on_transition(&mut self, t: &Transition<'_>) {
        self.0.lock().unwrap().push(format!("{:.3} {} {}->{} {}", t.time_s, t.node.path, t.from, t.to, t.note.unwrap_or("")));
    }
}

fn run(tree_yaml: &str, clock: Arc<dyn Clock>, opts: RunOptions) -> (Status, Vec<String>, Duration) {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().start_paused(true).build().unwrap();
    rt.block_on(async {
        let reg = registry(clock.clone());
        let mut tree = reel_engine::tree_from_str(tree_yaml, &reg).unwrap();
        let lines = Lines::default();
        tree.add_observer(Box::new(lines.clone()));
        let wall = tokio::time::Instant::now();
        let out = tree.run_with(opts, std::future::pending()).await.unwrap();
        let tokio_elapsed = wall.elapsed();
        let l = lines.0.lock().unwrap().clone();
        (out.status, l, tokio_elapsed)
    })
}

#[test]
fn a_wait_advances_the_backend_clock_not_the_wall() {
    let c = clock();
    let (status, lines, wall) = run("trees:\n  t:\n    wait: {duration: 2s}\n", c.clone(), RunOptions::default());
    assert_eq!(status, Status::Success);
    assert_eq!(c.now(), Duration::from_secs(2), "the wait stepped the simulated clock by its duration");
    assert_eq!(wall, Duration::ZERO, "no wall (tokio) time passed: {lines:?}");
    assert!(lines.last().unwrap().starts_with("2.000 t running->success"), "{lines:?}");
}

#[test]
fn a_timeout_measures_the_backend_clock() {
    // A 1 s timeout around a 1.5 s motion fails; around a 0.5 s one it succeeds — whatever the
    // pace of the wall clock.
    let slow = "trees:\n  t:\n    timeout: {duration: 1s, child: {move_for: {duration: 1.5s}}}\n";
    let fast = "trees:\n  t:\n    timeout: {duration: 1s, child: {move_for: {duration: 500ms}}}\n";
    for scale in [None, Some(1.0), Some(50.0)] {
        let opts = RunOptions { time_scale: scale, ..Default::default() };
        let (s, lines, _) = run(slow, clock(), opts.clone());
        assert_eq!(s, Status::Failure, "scale {scale:?}: {lines:?}");
        let halted = lines.iter().find(|l| l.contains("t/move_for running->idle")).unwrap_or_else(|| panic!("{lines:?}"));
        assert!(halted.contains("`t` timed out after 1s"), "the halt names its cause: {halted}");
        let (s, lines, _) = run(fast, clock(), opts);
        assert_eq!(s, Status::Success, "scale {scale:?}: {lines:?}");
    }
}

#[test]
fn pacing_against_wall_time_changes_nothing_the_tree_sees() {
    let tree = "trees:\n  t:\n    retry:\n      max_attempts: 3\n      delay: 200ms\n      child:\n        sequence: [{move_for: {duration: 300ms}}, {timeout: {duration: 100ms, child: {move_for: {duration: 1s}}}}]\n";
    let (s1, free, wall_free) = run(tree, clock(), RunOptions::default());
    let c = clock();
    let (s2, paced, wall_paced) = run(tree, c.clone(), RunOptions { time_scale: Some(2.0), ..Default::default() });
    assert_eq!((s1, s2), (Status::Failure, Status::Failure));
    assert_eq!(free, paced, "same statuses at the same backend times");
    assert_eq!(wall_free, Duration::ZERO);
    // At half speed the run takes half its backend time in wall time (paused tokio time here).
    let half = c.now() / 2;
    assert!(c.now() >= Duration::from_millis(1600) && wall_paced + Duration::from_millis(50) >= half && wall_paced <= half + Duration::from_millis(50), "{:?} of backend time took {wall_paced:?}", c.now());
}

#[test]
fn halt_deadlines_and_substitution_delays_run_on_the_backend_clock() {
    let c = clock();
    let src = "trees:\n  t:\n    sequence: [{move_for: {name: grasp, duration: 5s}}, {wait: {duration: 1s}}]\n";
    let lib = reel_engine::Library::load_str("t.yaml", src);
    let sub = reel_engine::Substitution::new("grasp", vec![Status::Success], Duration::from_millis(250));
    let opts = reel_engine::BuildOptions { substitutions: vec![sub], ..Default::default() };
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().start_paused(true).build().unwrap();
    let status = rt.block_on(async {
        let (mut tree, _) = reel_engine::build(&lib, &registry(c.clone()), &opts).unwrap();
        tree.run().await.unwrap().status
    });
    assert_eq!(status, Status::Success);
    assert_eq!(c.now(), Duration::from_millis(1250), "the scripted grasp took its 250 ms on the clock, then the wait 1 s");
}
