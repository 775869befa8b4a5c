//! Developer entry point without the `magscan` binary:
//! `learn train pendulum CONFIG OUT [RESUME]`, `learn eval CKPT EPISODES SEED`, `learn bench [REPS]`.
use std::path::Path;

use magscan_policy::commands::{bench, eval_pendulum, train_command, EnvKind};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("train") => {
            let s = train_command(EnvKind::parse(&args[1])?, Path::new(&args[2]), Path::new(&args[3]), args.get(4).map(Path::new), &args.join(" "))?;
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
        _ => anyhow::bail!("usage: learn train|eval|bench ..."),
    }
    Ok(())
}
