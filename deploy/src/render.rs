//! `darl render`: a grid of frames of one episode, drawn with plotters.

use crate::policy::{Actor, PolicySpec};
use anyhow::{Context, Result, anyhow};
use darl_sim::{EnvBuilder, Robot, Task};
use plotters::prelude::*;
use std::path::Path;

/// Capsules of one frame: `(a, b, radius)` in world coordinates, and the torso x.
struct Frame {
    step: u32,
    capsules: Vec<([f32; 3], [f32; 3], f32)>,
    torso: [f32; 3],
}

/// What `render` reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RenderSummary {
    /// Task name.
    pub task: String,
    /// Steps the episode lasted (at most the requested steps).
    pub steps: u32,
    /// Whether the episode terminated before the requested steps.
    pub terminated: bool,
    /// Return over the rendered steps.
    pub episode_return: f64,
    /// Where the PNG was written.
    pub out: String,
}

const FRAMES: usize = 8;
const COLS: usize = 4;
const PANEL: (u32, u32) = (320, 240);

/// Runs one episode of up to `steps` steps and draws eight evenly spaced frames.
pub fn render(
    task: Task,
    seed: u64,
    steps: u32,
    policy: &PolicySpec,
    out: &Path,
) -> Result<RenderSummary> {
    anyhow::ensure!(steps > 0, "--steps must be at least 1");
    let mut env = EnvBuilder::new(task).build()?;
    let mut obs = vec![0.0; task.obs_dim()];
    let mut act = vec![0.0; task.act_dim()];
    let mut actor = Actor::new(policy, task, seed)?;
    env.reset(seed, &mut obs)?;
    let snap = |env: &darl_sim::Env, step| Frame {
        step,
        capsules: env.capsules(),
        torso: torso_position(env),
    };
    let mut frames = vec![snap(&env, 0)];
    let (mut ret, mut terminated, mut t) = (0.0f64, false, 0u32);
    while t < steps {
        actor.act(&obs, &mut act);
        let o = env.step(&act, &mut obs)?;
        ret += o.reward as f64;
        t += 1;
        frames.push(snap(&env, t));
        if o.terminated || o.truncated {
            terminated = o.terminated;
            break;
        }
    }
    let picked: Vec<&Frame> = (0..FRAMES)
        .map(|i| &frames[i * (frames.len() - 1) / (FRAMES - 1)])
        .collect();
    draw(task, seed, policy, &picked, out).with_context(|| format!("drawing {}", out.display()))?;
    Ok(RenderSummary {
        task: task.name().into(),
        steps: t,
        terminated,
        episode_return: ret,
        out: out.display().to_string(),
    })
}

fn torso_position(env: &darl_sim::Env) -> [f32; 3] {
    let q = env.qpos();
    match env.task().robot {
        Robot::Ant | Robot::Humanoid => [q[0], q[1], q[2]],
        _ => [q[0], 0.0, q[1]],
    }
}

/// World (x, y, z) to the panel plane: seen from the side, heights true to scale; the
/// 3D robots' depth (y) shifts them sideways so that limbs behind the torso stay visible.
fn project(task: Task, p: [f32; 3]) -> (f32, f32) {
    match task.robot {
        Robot::Ant | Robot::Humanoid => (p[0] + 0.5 * p[1], p[2]),
        _ => (p[0], p[2]),
    }
}

fn draw(task: Task, seed: u64, policy: &PolicySpec, frames: &[&Frame], out: &Path) -> Result<()> {
    crate::fonts::register()?;
    let rows = FRAMES.div_ceil(COLS);
    let title_h = 36;
    let size = (PANEL.0 * COLS as u32, PANEL.1 * rows as u32 + title_h);
    crate::plot::png(out, size, |root| {
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let (title, grid) = root.split_vertically(title_h);
        title
            .draw(&Text::new(
                format!("{task}: {} actions, seed {seed}", policy.name()),
                (10, 8),
                ("sans-serif", 20).into_font().color(&BLACK),
            ))
            .map_err(|e| anyhow!("{e}"))?;
        let z_top = match task.robot {
            Robot::Hopper | Robot::Walker2d => 1.7,
            Robot::HalfCheetah => 1.1,
            Robot::Ant => 1.3,
            Robot::Humanoid => 2.0,
        };
        let (w, h) = (PANEL.0 as f32, PANEL.1 as f32);
        let z_bottom = -0.25;
        let scale = (w / 2.6).min((h - 24.0) / (z_top - z_bottom));
        let body = RGBColor(204, 140, 80);
        let edge = RGBColor(110, 70, 30);
        for (panel, frame) in grid.split_evenly((rows, COLS)).iter().zip(frames) {
            let (cx, _) = project(task, frame.torso);
            let to_px = |u: f32, v: f32| -> (i32, i32) {
                (
                    ((u - cx) * scale + w / 2.0) as i32,
                    (h - 24.0 - (v - z_bottom) * scale) as i32,
                )
            };
            let e = |r: Result<(), DrawingAreaErrorKind<_>>| r.map_err(|e| anyhow!("{e:?}"));
            // Floor, with a tick every 0.5 m so that motion shows while the camera follows.
            let (_, floor_y) = to_px(0.0, 0.0);
            e(panel.draw(&Rectangle::new(
                [(0, floor_y), (w as i32, h as i32)],
                RGBColor(225, 235, 225).filled(),
            )))?;
            e(panel.draw(&PathElement::new(
                vec![(0, floor_y), (w as i32, floor_y)],
                BLACK.stroke_width(2),
            )))?;
            let first = ((cx - 2.0) / 0.5).floor() as i32;
            for k in first..first + 9 {
                let (x, _) = to_px(k as f32 * 0.5, 0.0);
                e(panel.draw(&PathElement::new(
                    vec![(x, floor_y), (x, floor_y + 8)],
                    BLACK,
                )))?;
            }
            // Far capsules first (only the Ant has depth).
            let mut caps: Vec<_> = frame.capsules.iter().collect();
            caps.sort_by(|p, q| (q.0[1] + q.1[1]).total_cmp(&(p.0[1] + p.1[1])));
            for (a, b, r) in caps {
                let (pa, pb) = (project(task, *a), project(task, *b));
                let (a_px, b_px) = (to_px(pa.0, pa.1), to_px(pb.0, pb.1));
                let r_px = (r * scale).max(1.5);
                let (dx, dy) = ((b_px.0 - a_px.0) as f32, (b_px.1 - a_px.1) as f32);
                let len = (dx * dx + dy * dy).sqrt().max(1e-6);
                let (nx, ny) = (-dy / len * r_px, dx / len * r_px);
                let off = |p: (i32, i32), s: f32| {
                    ((p.0 as f32 + s * nx) as i32, (p.1 as f32 + s * ny) as i32)
                };
                e(panel.draw(&Polygon::new(
                    vec![
                        off(a_px, 1.0),
                        off(b_px, 1.0),
                        off(b_px, -1.0),
                        off(a_px, -1.0),
                    ],
                    body.filled(),
                )))?;
                for p in [a_px, b_px] {
                    e(panel.draw(&Circle::new(p, r_px as i32, body.filled())))?;
                }
                e(panel.draw(&PathElement::new(
                    vec![off(a_px, 1.0), off(b_px, 1.0)],
                    edge,
                )))?;
                e(panel.draw(&PathElement::new(
                    vec![off(a_px, -1.0), off(b_px, -1.0)],
                    edge,
                )))?;
            }
            e(panel.draw(&Text::new(
                format!("t = {} (x = {:.2} m)", frame.step, frame.torso[0]),
                (8, 6),
                ("sans-serif", 15).into_font().color(&BLACK),
            )))?;
            e(panel.draw(&Rectangle::new(
                [(0, 0), (w as i32 - 1, h as i32 - 1)],
                RGBColor(180, 180, 180),
            )))?;
        }
        root.present().map_err(|e| anyhow!("{e}"))?;
        Ok(())
    })
}
