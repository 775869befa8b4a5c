//! The DDS domain ids of the tests, all in one place.
//!
//! cargo runs the tests of one binary in parallel threads, several test binaries and pytest may run
//! at once, and a test's nodes only see each other by sharing a domain. So every test that talks
//! over DDS has its own domain (or a block of them), and nobody else uses it. A new DDS test adds an
//! entry here and uses the constant: the unit test below refuses duplicates and ids outside ROS's
//! range. Python tests read the same table from `magscan facts --json` ("test_domains").
//!
//! Not handed out to tests: 0 (ROS's default domain, what a user's own graph runs on), 7 (the
//! README's multi-host example) and 120..=123 (the README's and `runs/scaling/*.sh`'s measured runs);
//! see [`RESERVED`].

/// `count` consecutive domain ids from `first`, for a test that needs several.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    /// The first id.
    pub first: u16,
    /// How many ids.
    pub count: u16,
}

impl Block {
    /// The `i`-th id of the block. Panics (naming the block's size) if `i` is outside it.
    pub const fn id(self, i: u16) -> u16 {
        assert!(i < self.count, "domain block index out of range");
        self.first + i
    }

    /// Every id of the block.
    pub fn ids(self) -> std::ops::Range<u16> {
        self.first..self.first + self.count
    }
}

/// Domain ids that are not the tests': the default domain, the README's and `runs/scaling`'s.
pub const RESERVED: &[(&str, Block)] = &[
    ("ros_default", Block { first: 0, count: 1 }),
    ("readme_multi_host_example", Block { first: 7, count: 1 }),
    ("readme_and_runs_scaling", Block { first: 120, count: 4 }),
];

macro_rules! registry {
    (
        ids { $( $(#[doc = $d:literal])* $id:ident = $v:literal; )* }
        blocks { $( $(#[doc = $bd:literal])* $blk:ident = $first:literal + $n:literal; )* }
    ) => {
        $( $(#[doc = $d])* pub const $id: u16 = $v; )*
        $( $(#[doc = $bd])* pub const $blk: Block = Block { first: $first, count: $n }; )*
        /// Every entry above: its name and its ids (a single id is a block of one).
        pub const ALL: &[(&str, Block)] = &[
            $( (stringify!($id), Block { first: $id, count: 1 }), )*
            $( (stringify!($blk), $blk), )*
        ];
    };
}

registry! {
    ids {
        // Python (tests/python/), read through `magscan facts --json`.
        /// test_bags_manual.py: the held-key regression (a real-time manual run).
        PY_BAGS_MANUAL = 43;
        /// test_graph_gids.py: a Cyclone peer reads our graph information.
        PY_GRAPH_GIDS = 82;
        /// test_discovery_veth.py: every case runs in a network namespace of its own, so one id serves all.
        PY_DISCOVERY_VETH = 190;

        // nodes/common (magscan_ros) unit tests.
        /// node.rs: `regression_param_set_is_refused_with_a_reason_not_accepted_and_ignored`.
        ROS_NODE_PARAM_PROBE = 72;
        /// node.rs: `regression_a_sample_received_before_its_writer_left_can_still_be_taken`.
        ROS_NODE_WRITER_LEFT = 73;

        // tests/tests/closed_loop.rs (magscan_e2e).
        /// `lockstep_over_dds_reproduces_the_in_process_rollout_bit_for_bit`.
        E2E_LOCKSTEP_BIT_FOR_BIT = 61;
        /// tests/tests/hop_trace.rs: `every_step_of_a_lockstep_loop_has_its_five_legs`.
        E2E_HOP_TRACE = 68;
        /// `the_sim_ends_the_episode_on_the_environments_bounds_and_says_why_on_episode`.
        E2E_BOUNDS_END = 62;
        /// `lockstep_with_a_sampling_checkpoint_equals_the_in_process_sampled_rollout`.
        E2E_SAMPLING_CHECKPOINT = 63;
        /// `lockstep_with_an_extended_observation_checkpoint_equals_the_in_process_rollout`.
        E2E_EXTENDED_OBSERVATION = 64;
        /// `two_closed_loops_in_two_namespaces_on_one_domain_each_equal_their_in_process_rollout`.
        E2E_TWO_NAMESPACES = 65;
        /// `regression_lockstep_episodes_after_the_first_equal_their_in_process_rollouts`.
        E2E_EPISODES_AFTER_THE_FIRST = 66;
        /// `lockstep_with_the_generalist_in_its_own_world_equals_the_in_process_rollout`.
        E2E_RELATIVE_OBSERVATION = 67;

        // tests/tests/graph.rs (magscan_e2e).
        /// `clock_has_one_type_on_the_graph`.
        E2E_GRAPH_CLOCK_TYPE = 71;

        // tests/tests/bad_commands.rs (magscan_e2e).
        /// `nan_and_inf_commands_are_rejected_and_stop_the_magnet_without_breaking_the_loop`.
        E2E_BAD_COMMANDS_NAN = 91;
        /// `a_lost_command_stream_stops_the_magnet_after_the_watchdog_timeout`.
        E2E_BAD_COMMANDS_WATCHDOG = 92;

        // nodes/recorder_node.
        /// examples/closed_loop_bag.rs's default (run by tests/python/test_bags_closed_loop.py).
        RECORDER_CLOSED_LOOP_BAG = 93;
        /// tests/dds_burst.rs: `a_burst_is_recorded_without_loss`.
        RECORDER_DDS_BURST = 94;

        // nodes/train_nodes/tests/graph.rs (processes; hosts.sh gets its id as an argument).
        /// `ppo_with_two_worker_processes_equals_magscan_train_byte_for_byte`.
        TRAIN_TWO_WORKERS = 110;
        /// `a_killed_worker_is_dropped_and_the_learner_finishes_with_the_rest`.
        TRAIN_KILLED_WORKER = 111;
        /// `a_worker_that_joins_late_starts_from_the_current_weights`.
        TRAIN_LATE_WORKER = 112;
        /// `a_killed_learner_resumed_picks_its_workers_up_and_ends_with_the_uninterrupted_policy`.
        TRAIN_RESUMED_LEARNER = 113;
        /// `ppo_across_three_network_namespaces_equals_magscan_train` (tests/hosts.sh).
        TRAIN_THREE_NAMESPACES = 114;
        /// `asynchronous_sac_over_dds_streams_transitions_to_the_learner`.
        TRAIN_ASYNC_SAC = 115;

        // tests/src/bin/bench.rs (magscan_dds_bench, run by hand).
        /// The real-time latency figure.
        BENCH_LATENCY = 140;
    }
    blocks {
        /// test_interop_cyclone.py: [ours first, Cyclone first].
        PY_INTEROP_CYCLONE = 41 + 2;
        /// test_bags_play.py: [the recording, the replay].
        PY_BAGS_PLAY = 44 + 2;
        /// test_signals.py: [teleop hang-up, teleop Ctrl-C, manual.sh SIGHUP].
        PY_SIGNALS = 78 + 3;
        /// test_manual.py: [manual.sh at the workspace edge, the same drive with the RL bounds, the teleop screen].
        PY_MANUAL = 180 + 3;
        /// test_params_cyclone.py: `ros2 param` in rmw_cyclonedds' request/reply mapping: [the sim, policy + teleop, the recorder].
        PY_PARAMS_CYCLONE = 191 + 3;
        /// test_foxglove.py: [the live loop, closed_loop.sh --foxglove, manual.sh --foxglove].
        PY_FOXGLOVE = 184 + 3;
        /// tests/tests/closed_loop.rs `every_start_order_reaches_a_running_loop`: one per start order.
        E2E_START_ORDERS = 100 + 6;
        /// bench.rs lock-step episodes, one per run (runs beyond the block reuse it in turn).
        BENCH_LOCKSTEP = 150 + 20;
        /// bench.rs start orders, one per order.
        BENCH_START_ORDERS = 170 + 6;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::MAX_DOMAIN_ID;

    #[test]
    fn every_test_domain_is_in_range_and_no_two_tests_share_one() {
        let mut owner = std::collections::BTreeMap::new();
        for (name, block) in ALL.iter().chain(RESERVED) {
            assert!(block.count >= 1, "{name}: an empty block");
            for id in block.ids() {
                assert!(id <= MAX_DOMAIN_ID, "{name}: domain {id} is outside 0..={MAX_DOMAIN_ID}");
                if let Some(other) = owner.insert(id, *name) {
                    panic!("domain {id} is given to both {other} and {name}");
                }
            }
        }
        let names: std::collections::BTreeSet<_> = ALL.iter().map(|(n, _)| n).collect();
        assert_eq!(names.len(), ALL.len(), "a name appears twice");
    }

    #[test]
    fn a_block_hands_out_its_own_ids_only() {
        let b = Block { first: 100, count: 3 };
        assert_eq!(b.ids().collect::<Vec<_>>(), vec![100, 101, 102]);
        assert_eq!((b.id(0), b.id(2)), (100, 102));
        assert!(std::panic::catch_unwind(|| b.id(3)).is_err());
    }
}
