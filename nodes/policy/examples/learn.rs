//! Developer entry point without the `magscan` binary:
//! `learn train pendulum CONFIG OUT [RESUME]`, `learn eval CKPT EPISODES SEED`, `learn bench [REPS]`.
use std::path::Path;

use magscan_policy::commands::{bench, eval_pendulum, train_command, EnvSpec};
use sim_core::env::{EnvConfig, ObsSet};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("train") => {
            let spec = match args[1].as_str() {
                "pendulum" => EnvSpec::Pendulum,
                "capsule" => EnvSpec::Capsule(EnvConfig::default()),
                "capsule-extended" => EnvSpec::Capsule(EnvConfig { observation: ObsSet::Extended, ..EnvConfig::default() }),
                other => anyhow::bail!("unknown env {other}"),
            };
            let s = train_command(&spec, Path::new(&args[2]), Path::new(&args[3]), args.get(4).map(Path::new), None, None, &args.join(" "))?;
            println!("{s:?}");
            if args[1] == "pendulum" {
                let e = eval_pendulum(&s.policy_path, 10, 1000)?;
                println!("eval: {}", serde_json::to_string(&e)?);
            }
        }
        Some("eval") => println!("{}", serde_json::to_string(&eval_pendulum(Path::new(&args[1]), args[2].parse()?, args[3].parse()?)?)?),
        Some("bench") => {
            let reps = args.get(1).map(|r| r.parse()).transpose()?.unwrap_or(50);
            for act in ["relu", "swish"] {
                println!("{}", serde_json::to_string(&bench(13, 2, reps, act))?);
            }
        }
        Some("envbench") => {
            use sim_core::env::{CapsuleEnv, Environment};
            let mut env = CapsuleEnv::new(EnvConfig::default())?;
            let t = std::time::Instant::now();
            for s in 0..10 {
                env.reset(s);
            }
            let reset_ms = t.elapsed().as_secs_f64() * 100.0;
            env.reset(0);
            let t = std::time::Instant::now();
            let mut n = 0;
            for k in 0..500 {
                let a = [((k as f32) * 0.1).sin(), ((k as f32) * 0.07).cos()];
                let st = env.step(&a);
                n += 1;
                if st.terminated || st.truncated {
                    env.reset(k);
                }
            }
            println!("capsule reset {reset_ms:.2} ms, step {:.3} ms", t.elapsed().as_secs_f64() * 1e3 / n as f64);
        }
        _ => anyhow::bail!("usage: learn train|eval|bench|envbench ..."),
    }
    Ok(())
}
