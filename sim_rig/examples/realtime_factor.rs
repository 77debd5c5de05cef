//! Real-time factor of the whole rig (2 wings × 50 elements, every truth term, default
//! actuators, 1 kHz default sensor), by wall time and by this process's CPU time (Linux
//! `/proc/self/stat`), so that the figure is meaningful on a shared machine.
//!
//! `cargo run --release -p sim_rig --example realtime_factor [simulated seconds]`

use std::time::Instant;

use kinematics::fit::periodic_closure;
use kinematics::seed::global_wingbeat;
use kinematics::wingbeat::{PerAngle, PerWing, Wingbeat};
use sim_rig::{Rig, RigConfig};

fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn angles(wb: &Wingbeat, t: f64) -> PerWing<PerAngle<f64>> {
    PerWing::from_fn(|w| {
        let s = wb.wing_state(w, t);
        PerAngle {
            stroke: s.stroke[0],
            deviation: s.deviation[0],
            rotation: s.rotation[0],
        }
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let secs: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(60.0);
    let mut wb = periodic_closure(&global_wingbeat())?;
    wb.frequency_hz = 0.26;
    let mut rig = Rig::new(RigConfig::default(), 1)?;
    let map = rig.motor_map().clone();
    rig.set_rest_pose(&angles(&wb, 0.0))?;
    let dt = 1e-3;
    let n = (secs / dt) as usize;
    let cmds = (1..=n)
        .map(|k| map.commands(&angles(&wb, k as f64 * dt)))
        .collect::<Result<Vec<_>, _>>()?;
    let (c0, w0) = (cpu_seconds(), Instant::now());
    let mut samples = 0usize;
    for c in &cmds {
        samples += rig.step(c, dt)?.sensor.is_some() as usize;
    }
    let wall = w0.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(c0).map(|(a, b)| a - b);
    println!("simulated {secs} s ({n} steps, {samples} sensor samples)");
    println!("wall {wall:.3} s → real-time factor {:.0}×", secs / wall);
    if let Some(cpu) = cpu {
        println!(
            "cpu  {cpu:.3} s → real-time factor {:.0}× (per CPU second)",
            secs / cpu
        );
    }
    Ok(())
}
