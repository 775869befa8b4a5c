//! Exact resume: the pieces of a training state that a checkpoint carries besides the networks, so a
//! run resumed from any `checkpoint.safetensors` the trainer wrote ends with the same
//! `policy.safetensors` bytes as the run that was never interrupted.
//!
//! What is saved, and where:
//! * networks (as before) plus each trainable parameter's burn `ParamId`, so the Adam record (moments
//!   and step count, keyed by parameter id) applies to the restored networks: blob `{name}_adam`;
//! * every RNG stream as (seed, stream, word position) of its ChaCha8 generator;
//! * counters and schedule positions (the step; SAC's update count and start step);
//! * SAC's replay buffer (`state.replay.*` tensors); PPO's partial rollout (`state.rollout.*`);
//! * the trainer's loop state (episode returns and lengths so far, the CSV window, the next summary and
//!   checkpoint steps) and, per environment, its episode seed and the actions taken since that
//!   episode began: environments are deterministic, so resetting with the seed and replaying the
//!   actions rebuilds their state exactly, whatever the environment.
//!
//! Floats in the JSON part are stored as their bit patterns (`f64::to_bits`), so nothing depends on
//! decimal round trips.

use crate::error::{Context, Error};
use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::ModuleOptimizer;
use burn::tensor::{Bytes, Tensor};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{Checkpoint, STATE_PREFIX};

/// A ChaCha8 generator's exact position.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    /// The 32-byte key.
    pub seed: Vec<u8>,
    /// Stream id.
    pub stream: u64,
    /// Word position (u128, as a decimal string: JSON numbers stop at 64 bits).
    pub word_pos: String,
}

impl RngState {
    /// The state of `rng`.
    pub fn of(rng: &ChaCha8Rng) -> Self {
        RngState { seed: rng.get_seed().to_vec(), stream: rng.get_stream(), word_pos: rng.get_word_pos().to_string() }
    }

    /// A generator at exactly this position.
    pub fn restore(&self) -> crate::Result<ChaCha8Rng> {
        use rand::SeedableRng;
        let seed: [u8; 32] = self.seed.as_slice().try_into().map_err(|_| Error::TrainingState(format!("RNG seed has {} bytes, expected 32", self.seed.len())))?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos.parse().map_err(|_| Error::TrainingState(format!("RNG word position `{}` is not a number", self.word_pos)))?);
        Ok(rng)
    }
}

/// The ids of a module's parameters in visiting order.
pub fn param_ids<M: Module>(module: &M) -> Vec<u64> {
    struct Ids(Vec<u64>);
    impl ModuleVisitor for Ids {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.0.push(param.id.val());
        }
    }
    let mut ids = Ids(Vec::new());
    module.visit(&mut ids);
    ids.0
}

/// Gives a module's parameters the ids `ids` (in visiting order), keeping values and grad flags, so an
/// optimizer record saved for the original module applies to this one.
pub fn with_param_ids<M: Module>(module: M, ids: &[u64]) -> crate::Result<M> {
    use burn::module::ModuleMapper;
    struct SetIds<'a> {
        ids: &'a [u64],
        next: usize,
    }
    impl ModuleMapper for SetIds<'_> {
        fn map_float<const D: usize>(&mut self, mut param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            if let Some(&id) = self.ids.get(self.next) {
                param.id = ParamId::from(id);
            }
            self.next += 1;
            param
        }
    }
    let count = param_ids(&module).len();
    ensure!(count == ids.len(), TrainingState, "training state has {} parameter ids, the network {count}", ids.len());
    let mut mapper = SetIds { ids, next: 0 };
    Ok(module.map(&mut mapper))
}

/// Stores an optimizer's record (Adam moments and step counts) as blob `name`.
pub fn put_optimizer(ck: &mut Checkpoint, name: &str, optim: &ModuleOptimizer) {
    let bytes = optim.into_bytes().expect("an in-memory optimizer record always serialises");
    ck.blobs.insert(name.to_string(), bytes.to_vec());
}

/// Restores blob `name` into a fresh optimizer.
pub fn get_optimizer(ck: &Checkpoint, name: &str, fresh: ModuleOptimizer) -> crate::Result<ModuleOptimizer> {
    let bytes = ck.blobs.get(name).ok_or_else(|| Error::TrainingState(format!("training state lacks `{name}`")))?;
    fresh.from_bytes(Bytes::from_bytes_vec(bytes.clone())).map_err(|e| Error::TrainingState(format!("training state `{name}`: {e:?}")))
}

/// Stores an f32 array of the training state (tensor `state.{name}`, shape `[rows, cols]`).
pub fn put_array(ck: &mut Checkpoint, name: &str, rows: usize, cols: usize, values: Vec<f32>) {
    debug_assert_eq!(values.len(), rows * cols);
    ck.put(&format!("{STATE_PREFIX}{name}"), vec![rows, cols], values);
}

/// An f32 array of the training state with `cols` columns; returns (rows, values).
pub fn get_array(ck: &Checkpoint, name: &str, cols: usize) -> crate::Result<(usize, Vec<f32>)> {
    let key = format!("{STATE_PREFIX}{name}");
    let (shape, v) = ck.tensors.get(&key).ok_or_else(|| Error::TrainingState(format!("training state lacks `{name}`")))?;
    ensure!(shape.len() == 2 && shape[1] == cols, TrainingState, "training state `{name}` has shape {shape:?}, expected [_, {cols}]");
    Ok((shape[0], v.clone()))
}

/// The JSON part of the training state, parsed (`None` for checkpoints written before exact resume).
pub fn state_of<T: for<'de> Deserialize<'de>>(ck: &Checkpoint) -> crate::Result<Option<T>> {
    ck.state.as_deref().map(|s| serde_json::from_str(s).context("training state is not valid")).transpose()
}

/// Training-state JSON of a learner plus the trainer, as stored in metadata `train_state`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct StateDoc {
    /// The learner's part.
    pub learner: serde_json::Value,
    /// The trainer loop's part.
    pub trainer: serde_json::Value,
    /// The distributed learner's part (policy version, workers); absent in-process.
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub distributed: serde_json::Value,
}

/// Sets the distributed learner's part of the training state.
pub fn set_distributed(ck: &mut Checkpoint, value: serde_json::Value) {
    let mut doc: StateDoc = ck.state.as_deref().and_then(|s| serde_json::from_str(s).ok()).unwrap_or_default();
    doc.distributed = value;
    ck.state = Some(serde_json::to_string(&doc).expect("JSON values always serialise"));
}

/// The distributed learner's part of the training state (`None` when absent).
pub fn get_distributed<T: for<'de> Deserialize<'de>>(ck: &Checkpoint) -> crate::Result<Option<T>> {
    let Some(doc) = state_of::<StateDoc>(ck)? else { return Ok(None) };
    if doc.distributed.is_null() {
        return Ok(None);
    }
    Ok(Some(serde_json::from_value(doc.distributed).context("distributed training state is not valid")?))
}

/// Sets one part of the checkpoint's training state.
pub fn set_part(ck: &mut Checkpoint, learner: bool, value: serde_json::Value) {
    let mut doc: StateDoc = ck.state.as_deref().and_then(|s| serde_json::from_str(s).ok()).unwrap_or_default();
    if learner {
        doc.learner = value;
    } else {
        doc.trainer = value;
    }
    ck.state = Some(serde_json::to_string(&doc).expect("JSON values always serialise"));
}

/// One part of the checkpoint's training state (`None` when the checkpoint has none).
pub fn get_part<T: for<'de> Deserialize<'de>>(ck: &Checkpoint, learner: bool) -> crate::Result<Option<T>> {
    let Some(doc) = state_of::<StateDoc>(ck)? else { return Ok(None) };
    let v = if learner { doc.learner } else { doc.trainer };
    if v.is_null() {
        return Ok(None);
    }
    Ok(Some(serde_json::from_value(v).context("training state is not valid")?))
}
