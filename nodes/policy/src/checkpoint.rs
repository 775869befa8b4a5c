//! Checkpoints in safetensors: every network's weights (linear weights `[out, in]` as PyTorch
//! stores them), the observation-normalisation statistics, and as string metadata the format tag,
//! algorithm, environment kind, observation set, dimensions, step and the whole behaviour config as
//! JSON. Load errors are one line naming the file and the problem.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use crate::error::Error;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::config::{Activation, Behavior};
use crate::networks::{PlainLinear, RunningNorm};

/// Format tag written into every checkpoint.
pub const FORMAT: &str = "magscan-policy/1";

/// What a checkpoint says about itself.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointMeta {
    /// "ppo" or "sac".
    pub algo: String,
    /// Environment kind trained on ("capsule", "pendulum").
    pub env_kind: String,
    /// Observation set name (`sim_core::env::ObsSet::name`: "paper", "extended", "relative", "frontier"; "pendulum" for Pendulum).
    pub obs_set: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub action_dim: usize,
    /// Environment steps trained so far.
    pub step: u64,
    /// The behaviour config it was trained with.
    pub behavior: Behavior,
}

/// Prefix of the tensors that belong to the training state (resume only, never in a policy file).
pub const STATE_PREFIX: &str = "state.";

/// An in-memory checkpoint: named f32 tensors plus normalisation statistics and metadata, and for a
/// run's `checkpoint.safetensors` the whole training state (see [`crate::resume`]).
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// Metadata.
    pub meta: CheckpointMeta,
    /// Observation normalisation.
    pub norm: RunningNorm,
    /// name → (shape, values).
    pub tensors: BTreeMap<String, (Vec<usize>, Vec<f32>)>,
    /// Opaque byte blobs of the training state (optimizer records), saved as U8 tensors under [`STATE_PREFIX`].
    pub blobs: BTreeMap<String, Vec<u8>>,
    /// The training state's scalars (counters, RNG positions, ...) as JSON, metadata key `train_state`.
    pub state: Option<String>,
}

impl Checkpoint {
    /// An empty checkpoint.
    pub fn new(meta: CheckpointMeta, norm: RunningNorm) -> Self {
        Checkpoint { meta, norm, tensors: BTreeMap::new(), blobs: BTreeMap::new(), state: None }
    }

    /// The same checkpoint without its training state: what `policy.safetensors` holds.
    pub fn policy_only(&self) -> Checkpoint {
        let tensors = self.tensors.iter().filter(|(k, _)| !k.starts_with(STATE_PREFIX)).map(|(k, v)| (k.clone(), v.clone())).collect();
        Checkpoint { meta: self.meta.clone(), norm: self.norm.clone(), tensors, blobs: BTreeMap::new(), state: None }
    }

    /// Whether the checkpoint carries a training state (written since exact resume exists).
    pub fn has_train_state(&self) -> bool {
        self.state.is_some()
    }

    /// Adds an MLP's layers under `prefix` (`prefix.layers.{i}.weight|bias`).
    pub fn put_layers(&mut self, prefix: &str, layers: &[PlainLinear]) {
        for (i, l) in layers.iter().enumerate() {
            self.tensors.insert(format!("{prefix}.layers.{i}.weight"), (vec![l.d_out, l.d_in], l.weight.clone()));
            self.tensors.insert(format!("{prefix}.layers.{i}.bias"), (vec![l.d_out], l.bias.clone()));
        }
    }

    /// Adds one tensor.
    pub fn put(&mut self, name: &str, shape: Vec<usize>, values: Vec<f32>) {
        self.tensors.insert(name.to_string(), (shape, values));
    }

    /// A tensor by name with an expected shape.
    pub fn get(&self, name: &str, shape: &[usize]) -> crate::Result<Vec<f32>> {
        let (s, v) = self.tensors.get(name).ok_or_else(|| Error::Checkpoint(format!("tensor `{name}` is missing")))?;
        if s != shape {
            fail!(Checkpoint, "tensor `{name}` has shape {s:?}, expected {shape:?}");
        }
        Ok(v.clone())
    }

    /// The MLP under `prefix`, checking that its first layer takes `d_in` inputs, its last gives
    /// `d_out` outputs, and consecutive shapes chain.
    pub fn get_layers(&self, prefix: &str, d_in: usize, d_out: usize) -> crate::Result<Vec<PlainLinear>> {
        let mut layers = Vec::new();
        let mut expected_in = d_in;
        for i in 0.. {
            let wname = format!("{prefix}.layers.{i}.weight");
            let Some((shape, w)) = self.tensors.get(&wname) else { break };
            if shape.len() != 2 || shape[1] != expected_in {
                fail!(Checkpoint, "tensor `{wname}` has shape {shape:?}, expected [_, {expected_in}]");
            }
            let out = shape[0];
            let b = self.get(&format!("{prefix}.layers.{i}.bias"), &[out])?;
            layers.push(PlainLinear { weight: w.clone(), bias: b, d_in: expected_in, d_out: out });
            expected_in = out;
        }
        if layers.is_empty() {
            fail!(Checkpoint, "tensor `{prefix}.layers.0.weight` is missing");
        }
        if expected_in != d_out {
            fail!(Checkpoint, "network `{prefix}` outputs {expected_in} values, expected {d_out}");
        }
        Ok(layers)
    }

    /// The hidden activation recorded in the config.
    pub fn activation(&self) -> Activation {
        self.meta.behavior.network_settings.activation
    }

    /// Writes the checkpoint (to a temporary file renamed into place, so a crash never leaves a
    /// half-written checkpoint).
    pub fn save(&self, path: &Path) -> crate::Result<()> {
        write_atomically(path, &self.to_bytes()?)
    }

    /// The checkpoint as safetensors bytes (what [`Checkpoint::save`] writes; distributed training
    /// sends them in `PolicyWeights`).
    pub fn to_bytes(&self) -> crate::Result<Vec<u8>> {
        let mut raw: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = Vec::new();
        for (name, (shape, v)) in &self.tensors {
            raw.push((name.clone(), Dtype::F32, shape.clone(), v.iter().flat_map(|x| x.to_le_bytes()).collect()));
        }
        for (name, bytes) in &self.blobs {
            raw.push((format!("{STATE_PREFIX}{name}"), Dtype::U8, vec![bytes.len()], bytes.clone()));
        }
        let f64s = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let d = self.norm.mean.len();
        raw.push(("obs_norm.mean".into(), Dtype::F64, vec![d], f64s(&self.norm.mean)));
        raw.push(("obs_norm.var".into(), Dtype::F64, vec![d], f64s(&self.norm.var)));
        raw.push(("obs_norm.count".into(), Dtype::F64, vec![1], f64s(&[self.norm.count])));
        let views = raw
            .iter()
            .map(|(n, dt, s, b)| Ok((n.clone(), TensorView::new(*dt, s.clone(), b)?)))
            .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()?;
        let m = &self.meta;
        let mut metadata: HashMap<String, String> = [
            ("format", FORMAT.to_string()),
            ("algo", m.algo.clone()),
            ("env_kind", m.env_kind.clone()),
            ("obs_set", m.obs_set.clone()),
            ("obs_dim", m.obs_dim.to_string()),
            ("action_dim", m.action_dim.to_string()),
            ("step", m.step.to_string()),
            ("obs_norm_enabled", self.norm.enabled.to_string()),
            ("config", serde_json::to_string(&m.behavior)?),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        if let Some(state) = &self.state {
            metadata.insert("train_state".into(), state.clone());
        }
        sorted_header(safetensors::serialize(views, Some(metadata))?)
    }

    /// Reads a checkpoint; every failure is one line naming the file.
    pub fn load(path: &Path) -> crate::Result<Self> {
        let shown = path.display();
        let bytes = std::fs::read(path).map_err(|e| Error::Checkpoint(format!("cannot read checkpoint {shown}: {e}")))?;
        Self::from_bytes(&bytes).map_err(|e| e.context(format!("checkpoint {shown}")))
    }

    /// Reads a checkpoint from safetensors bytes; errors are one line.
    pub fn from_bytes(bytes: &[u8]) -> crate::Result<Self> {
        let st = SafeTensors::deserialize(bytes).map_err(|e| Error::Checkpoint(format!("not a valid safetensors file ({e})")))?;
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| Error::Checkpoint(format!("not a valid safetensors file ({e})")))?;
        let md = header.metadata().clone().unwrap_or_default();
        let field = |k: &str| md.get(k).cloned().ok_or_else(|| Error::Checkpoint(format!("metadata `{k}` is missing (not a magscan policy?)")));
        let format = field("format")?;
        if format != FORMAT {
            fail!(Checkpoint, "unsupported format `{format}`, expected `{FORMAT}`");
        }
        let num = |k: &str| -> crate::Result<u64> { field(k)?.parse().map_err(|_| Error::Checkpoint(format!("metadata `{k}` is not a number"))) };
        let behavior: Behavior =
            serde_json::from_str(&field("config")?).map_err(|e| Error::Checkpoint(format!("metadata `config` is not a valid config ({e})")))?;
        let meta = CheckpointMeta {
            algo: field("algo")?,
            env_kind: field("env_kind")?,
            obs_set: field("obs_set")?,
            obs_dim: num("obs_dim")? as usize,
            action_dim: num("action_dim")? as usize,
            step: num("step")?,
            behavior,
        };
        let mut tensors = BTreeMap::new();
        let mut blobs = BTreeMap::new();
        let mut f64_tensors: HashMap<String, Vec<f64>> = HashMap::new();
        for (name, view) in st.tensors() {
            match view.dtype() {
                Dtype::U8 if name.starts_with(STATE_PREFIX) => {
                    blobs.insert(name[STATE_PREFIX.len()..].to_string(), view.data().to_vec());
                }
                Dtype::F32 => {
                    let v = view.data().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
                    tensors.insert(name, (view.shape().to_vec(), v));
                }
                Dtype::F64 => {
                    let v = view
                        .data()
                        .chunks_exact(8)
                        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                        .collect();
                    f64_tensors.insert(name, v);
                }
                other => fail!(Checkpoint, "tensor `{name}` has unsupported dtype {other:?}"),
            }
        }
        let mut stat = |k: &str, len: usize| -> crate::Result<Vec<f64>> {
            let v = f64_tensors.remove(k).ok_or_else(|| Error::Checkpoint(format!("tensor `{k}` is missing")))?;
            if v.len() != len {
                fail!(Checkpoint, "tensor `{k}` has {} values, expected {len}", v.len());
            }
            Ok(v)
        };
        let norm = RunningNorm {
            mean: stat("obs_norm.mean", meta.obs_dim)?,
            var: stat("obs_norm.var", meta.obs_dim)?,
            count: stat("obs_norm.count", 1)?[0],
            enabled: field("obs_norm_enabled")? == "true",
        };
        Ok(Checkpoint { meta, norm, tensors, blobs, state: md.get("train_state").cloned() })
    }
}

/// Writes `bytes` to `path` so that a crash or SIGKILL at any moment leaves either the old file or the
/// new one: a temporary file beside it, fsync, rename over the old one, fsync of the directory.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> crate::Result<()> {
    use std::io::Write;
    let mut tmp_name = path.file_name().map(|f| f.to_os_string()).unwrap_or_default();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    };
    write().map_err(|e| Error::file("cannot write", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::file("cannot write", &path, e))?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // The rename is durable once the directory entry is; some filesystems refuse to open a directory.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// The same safetensors bytes with the header's keys in sorted order. safetensors writes the metadata
/// from a `HashMap`, whose order changes from one map to the next, so two saves of one checkpoint
/// differed byte for byte; sorted, the same training command gives the same file.
fn sorted_header(mut bytes: Vec<u8>) -> crate::Result<Vec<u8>> {
    let n = u64::from_le_bytes(bytes[..8].try_into()?) as usize;
    let mut header: BTreeMap<String, serde_json::Value> = serde_json::from_slice(&bytes[8..8 + n])?;
    if let Some(metadata) = header.get_mut("__metadata__") {
        let entries: BTreeMap<String, String> = serde_json::from_value(metadata.take())?;
        *metadata = serde_json::to_value(entries)?;
    }
    let sorted = serde_json::to_vec(&header)?;
    ensure!(sorted.len() <= n, Checkpoint, "checkpoint header grew when sorted");
    bytes[8..8 + sorted.len()].copy_from_slice(&sorted);
    bytes[8 + sorted.len()..8 + n].fill(b' '); // safetensors pads its header with spaces too
    Ok(bytes)
}

