//! The docking library in a robot's control loop:
//! `cargo run --release -p tagtrail-dock --example robot_loop`.
//!
//! A real robot supplies three things: camera images with their exposure times, wheel
//! odometry, and a base that takes (v, ω). Here the simulator's rendered world and base
//! stand in for them, so the example runs anywhere; the loop itself is what a robot runs.

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::SimConfig;
use tagtrail_dock::sim::kinematics::{Base, BaseModel};
use tagtrail_dock::sim::world::World;
use tagtrail_dock::{
    Command, DockConfig, Docker, Input, Method, Perception, PerceptionConfig, Phase, Roi,
};
use tagtrail_geometry::Rng;
use tagtrail_markers::Dictionary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Setup, once: the camera's calibration, the dock marker, the camera's mount on the robot.
    let sim = SimConfig::default();
    let config = DockConfig::default(); // mount, dock (id 7, 6 cm, goal 0.3 m out), gains
    let mut perception = Perception::new(
        sim.camera, // a real robot: its calibrated CameraModel (e.g. from `tagtrail calibrate`)
        Dictionary::predefined("DICT_4X4_50")?,
        config.dock.marker_id,
        config.dock.marker_side,
        PerceptionConfig::default(),
    )?;
    let mut docker = Docker::new(Method::Best, config.clone())?;

    // Stand-ins for the hardware: the dock at the world origin, the robot where navigation
    // left it (0.6 m short of the goal, 15° off).
    let mut world = World::new(&sim, &Se2::identity())?;
    let goal = Se2::new(config.dock.standoff, 0.0, std::f64::consts::PI);
    let mut base = Base::new(
        BaseModel::default(),
        goal.compose(&Se2::new(-0.6, 0.1, 0.26)),
        Rng::new(1),
    );
    let t_robot_camera = config.mount.t_robot_camera();

    let dt = 0.1; // 10 Hz control loop, one camera frame per step
    let mut command = Command::STOP;
    for step in 0..1200 {
        let now = step as f64 * dt;
        // 1. The newest image, if one arrived, through perception. (A robot just passes its
        //    full image; `perception.roi()` says which part will be read, if the camera can crop.)
        let image = world.render(
            &(base.truth.to_pose(0.0) * t_robot_camera),
            Roi::full(&sim.camera),
            command.v,
            command.w,
            step as u64,
        )?;
        // Odometry at the exposure lets perception carry the last sighting along: the window
        // is where the marker must be, and no whole image is searched while it is out of view.
        perception.predict(&base.odometry, &t_robot_camera);
        let frame = Some(perception.process(&image, now));
        // 2. One controller step with odometry.
        let out = docker.step(&Input {
            time: now,
            odometry: Some(base.odometry),
            frame,
        });
        // 3. Send the command to the base.
        command = out.command;
        for _ in 0..4 {
            base.advance(&command, dt / 4.0);
        }
        if step % 10 == 0 || out.phase.is_final() {
            println!(
                "t={now:5.1}s {:11} v={:+.3} m/s ω={:+.3} rad/s",
                out.phase.name(),
                command.v,
                command.w
            );
        }
        match out.phase {
            Phase::Docked => {
                let e = base.truth.inverse().compose(&goal);
                println!(
                    "docked: {:.1} mm from the goal, {:.2}° off",
                    e.distance() * 1000.0,
                    e.theta.abs().to_degrees()
                );
                return Ok(());
            }
            Phase::Failed(f) => {
                println!("failed: {f}");
                return Ok(());
            }
            _ => {}
        }
    }
    println!("still running after 120 s (the controller's own timeout should have ended it)");
    Ok(())
}
