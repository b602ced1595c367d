//! `invar robot inspect` and `invar robot dynamics`: a robot's tree, and its model at a state.

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use invar_model::{Dynamics, Model, ModelOptions};
use invar_robot::{ChainSpec, Robot};
use serde_json::json;
use std::path::PathBuf;

/// Robot subcommands.
#[derive(Subcommand)]
pub enum RobotCommand {
    /// Print the kinematic tree, joints, limits and masses, and whether the chain is usable
    /// (exits non-zero when it is not).
    Inspect {
        /// The URDF file.
        urdf: PathBuf,
        /// The chain's first link (default: the root link).
        #[arg(long)]
        base: Option<String>,
        /// The tool link (default: the deepest leaf link).
        #[arg(long)]
        tool: Option<String>,
    },
    /// Print tool position, J, J̇q̇, M, n and g at a state (the controller's model).
    Dynamics {
        /// The URDF file.
        urdf: PathBuf,
        /// Joint positions, comma-separated (rad or m).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
        q: Vec<f64>,
        /// Joint velocities, comma-separated (default zero).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        qd: Vec<f64>,
        /// The tool link (default: the deepest leaf link).
        #[arg(long)]
        tool: Option<String>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a robot subcommand, printing to stdout.
pub fn run(cmd: RobotCommand) -> Result<()> {
    match cmd {
        RobotCommand::Inspect { urdf, base, tool } => inspect(&urdf, base, tool),
        RobotCommand::Dynamics {
            urdf,
            q,
            qd,
            tool,
            json,
        } => dynamics(&urdf, &q, &qd, tool.as_deref(), json),
    }
}

fn load(urdf: &PathBuf) -> Result<Robot> {
    Robot::from_urdf_file(urdf).with_context(|| format!("loading robot {}", urdf.display()))
}

fn inspect(urdf: &PathBuf, base: Option<String>, tool: Option<String>) -> Result<()> {
    let robot = load(urdf)?;
    println!(
        "robot `{}` ({}): {} links, {} joints, {:.3} kg",
        robot.name,
        urdf.display(),
        robot.links.len(),
        robot.joints.len(),
        robot.total_mass()
    );
    println!("\ntree:");
    print_tree(&robot, 0, 1);
    println!("\njoints:");
    println!(
        "  {:<14} {:<10} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}  axis",
        "name", "type", "lower", "upper", "effort", "vel", "damping", "friction"
    );
    for j in &robot.joints {
        let a = j.axis;
        if j.kind.is_movable() {
            println!(
                "  {:<14} {:<10} {:>9.4} {:>9.4} {:>8.2} {:>8.2} {:>8.3} {:>8.3}  [{:.3} {:.3} {:.3}]",
                j.name,
                j.kind.as_str(),
                j.limits.lower,
                j.limits.upper,
                j.limits.effort,
                j.limits.velocity,
                j.damping,
                j.friction,
                a.x,
                a.y,
                a.z
            );
        } else {
            println!("  {:<14} {:<10}", j.name, j.kind.as_str());
        }
    }
    println!("\nlinks:");
    for l in &robot.links {
        match l.inertial {
            Some(i) => println!(
                "  {:<14} mass {:>7.3} kg  com [{:.4} {:.4} {:.4}]  {} visual, {} collision",
                l.name,
                i.mass,
                i.com.x,
                i.com.y,
                i.com.z,
                l.visuals.len(),
                l.collisions.len()
            ),
            None => println!("  {:<14} massless", l.name),
        }
    }
    let spec = ChainSpec {
        base,
        tool,
        ..ChainSpec::default()
    };
    match robot.chain(&spec) {
        Ok(chain) => {
            println!(
                "\nserial chain: {} DoF, tool frame `{}`",
                chain.dof(),
                robot.links[chain.tool_link].name
            );
            for (j, q) in &chain.locked {
                println!("  locked off the chain: `{}` at {q}", robot.joints[*j].name);
            }
            for w in chain.warnings(&robot) {
                println!("  warning: {}", w.located(urdf));
            }
            Ok(())
        }
        Err(e) => bail!("not usable as a serial chain: {e} (choose the chain with --base and --tool)"),
    }
}

/// Deepest indentation printed; deeper links print their depth instead, so that a long chain's
/// tree stays linear in size.
const MAX_INDENT: usize = 32;

/// The kinematic tree from `root`, depth first, without recursion (a chain may be thousands of
/// links deep) and with each link's children listed once.
fn print_tree(robot: &Robot, root: usize, depth: usize) {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, j) in robot.joints.iter().enumerate() {
        children[j.parent].push(k);
    }
    let indent = |d: usize| {
        if d <= MAX_INDENT {
            "  ".repeat(d)
        } else {
            format!("{}[depth {d}] ", "  ".repeat(MAX_INDENT))
        }
    };
    // (index, depth, is a joint): a joint's line comes right before its child's subtree.
    let mut stack = vec![(root, depth, false)];
    while let Some((i, d, joint)) = stack.pop() {
        if joint {
            let j = &robot.joints[i];
            println!("{}  └─ {} ({})", indent(d), j.name, j.kind.as_str());
            continue;
        }
        println!("{}{}", indent(d), robot.links[i].name);
        for &k in children[i].iter().rev() {
            stack.push((robot.joints[k].child, d + 2, false));
            stack.push((k, d, true));
        }
    }
}

fn dynamics(urdf: &PathBuf, q: &[f64], qd: &[f64], tool: Option<&str>, as_json: bool) -> Result<()> {
    let robot = load(urdf)?;
    let model = Model::new(&robot, tool, &ModelOptions::default())
        .with_context(|| format!("building the model of {}", urdf.display()))?;
    let n = model.dof();
    if q.len() != n {
        bail!(
            "--q has {} values; the robot has {n} joints ({})",
            q.len(),
            model.joint_names().join(", ")
        );
    }
    let qd = if qd.is_empty() { vec![0.0; n] } else { qd.to_vec() };
    if qd.len() != n {
        bail!("--qd has {} values; the robot has {n} joints", qd.len());
    }
    if let Some(x) = q.iter().chain(&qd).find(|x| !x.is_finite()) {
        bail!("state values must be finite, got {x}");
    }
    let mut d = Dynamics::default();
    model.evaluate(q, &qd, &mut d);
    let rows = |m: &dyn Fn(usize, usize) -> f64, r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..c).map(|j| m(i, j)).collect()).collect()
    };
    let jac = rows(&|i, j| d.jacobian[(i, j)], 3, n);
    let mass = rows(&|i, j| d.mass_matrix[(i, j)], n, n);
    let vec3 = |v: &nalgebra::Vector3<f64>| vec![v.x, v.y, v.z];
    if as_json {
        let out = json!({
            "robot": robot.name,
            "joints": model.joint_names(),
            "tool_frame": model.tool_frame(),
            "q": q,
            "qd": qd,
            "position": vec3(&d.position),
            "velocity": vec3(&d.velocity),
            "jacobian": jac,
            "jdot_qdot": vec3(&d.jdot_qdot),
            "mass_matrix": mass,
            "bias": d.bias.as_slice()[..n].to_vec(),
            "gravity": d.gravity.as_slice()[..n].to_vec(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:>12.6}")).collect::<Vec<_>>().join(" ");
    println!(
        "robot `{}`, tool frame `{}`, joints {}",
        robot.name,
        model.tool_frame(),
        model.joint_names().join(", ")
    );
    println!("q          {}", fmt(q));
    println!("qd         {}", fmt(&qd));
    println!("position   {}   (m, world)", fmt(&vec3(&d.position)));
    println!("velocity   {}   (m/s)", fmt(&vec3(&d.velocity)));
    println!("jdot_qdot  {}   (m/s²)", fmt(&vec3(&d.jdot_qdot)));
    println!("jacobian (linear, world):");
    for r in &jac {
        println!("           {}", fmt(r));
    }
    println!("mass_matrix:");
    for r in &mass {
        println!("           {}", fmt(r));
    }
    println!("bias n     {}   (N·m)", fmt(&d.bias.as_slice()[..n]));
    println!("gravity g  {}   (N·m)", fmt(&d.gravity.as_slice()[..n]));
    Ok(())
}
