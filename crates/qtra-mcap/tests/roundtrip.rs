//! Log → read back gives the in-memory run, and the file is what Foxglove
//! expects: one message per sample per topic, log time = simulation time,
//! `/tf` quaternions that are the logged Euler angles.

mod common;

use std::collections::HashMap;

use common::{assert_same, real_run, run_on};
use mcap::MessageStream;
use qtra_core::prelude::*;
use qtra_mcap::cdr::Cdr;
use qtra_mcap::messages::{AttitudeMsg, FrameTransform, TOPIC_ATTITUDE, TOPIC_CONTROL, TOPIC_METRICS, TOPIC_TF};
use qtra_mcap::quat::{matrix_of, matrix_zyx, Quat};
use qtra_mcap::{read_run, read_run_bytes, write_run_to, write_run_with, Encoding, WriterOptions};

fn with(encoding: Encoding) -> WriterOptions {
    WriterOptions { encoding, ..WriterOptions::default() }
}

#[test]
fn every_controller_on_every_scenario_reads_back_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("qtra-mcap-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for encoding in Encoding::ALL {
        for kind in ControllerKind::ALL {
            for sc in ScenarioKind::ALL {
                let (traj, info) = real_run(kind, sc, 1.5, 7);
                let path = dir.join(format!("{}-{}-{}.mcap", kind.name(), sc.name(), encoding.name()));
                let stats = write_run_with(&path, &traj, &info, with(encoding)).unwrap();
                assert_eq!(stats.samples, 1500);
                assert_eq!(stats.bytes, std::fs::metadata(&path).unwrap().len());
                let (back, info_back) = read_run(&path).unwrap();
                assert_same(&traj, &back);
                assert_eq!(info_back, info);
                assert!(back.metrics.is_some());
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_rigid_body_logs_its_actuators_and_reads_them_back() {
    let (traj, info) = run_on(PlantKind::RigidBody, ControllerKind::SmcSat, ScenarioKind::Disturbance, 1.0, 2);
    assert_eq!(traj.allocation_status.len(), traj.len());
    for encoding in Encoding::ALL {
        let (_, bytes) = write_run_to(Vec::new(), &traj, &info, with(encoding)).unwrap();
        let (back, info_back) = read_run_bytes(&bytes).unwrap();
        assert_eq!(info_back.plant, "rigid_body");
        assert_same(&traj, &back);
        let n = MessageStream::new(&bytes)
            .unwrap()
            .filter(|m| m.as_ref().unwrap().channel.topic == qtra_mcap::messages::TOPIC_ACTUATORS)
            .count();
        assert_eq!(n, traj.len());
    }
}

#[test]
fn the_nominal_plant_has_no_actuators_topic() {
    let (traj, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 0.1, 0);
    let (_, bytes) = write_run_to(Vec::new(), &traj, &info, WriterOptions::default()).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.channels.values().all(|c| c.topic != qtra_mcap::messages::TOPIC_ACTUATORS));
    let (back, _) = read_run_bytes(&bytes).unwrap();
    assert!(back.allocation_status.is_empty() && back.rotor_speed.is_empty());
}

#[test]
fn nan_status_fields_read_back_as_nan() {
    // DIPID has no sliding variable: its s, ṡ and μ are NaN in memory.
    let (traj, info) = real_run(ControllerKind::Dipid, ScenarioKind::Step, 0.2, 0);
    assert!(traj.sliding.iter().all(|v| v.is_nan()));
    for encoding in Encoding::ALL {
        let (_, bytes) = write_run_to(Vec::new(), &traj, &info, with(encoding)).unwrap();
        let (back, _) = read_run_bytes(&bytes).unwrap();
        assert!(back.sliding.iter().all(|v| v.is_nan()));
        assert_same(&traj, &back);
    }
}

#[test]
fn cdr_keeps_infinities_and_nan_bits_json_cannot() {
    let (mut traj, info) = real_run(ControllerKind::SmcSat, ScenarioKind::Step, 0.05, 0);
    traj.mu[0] = f64::INFINITY;
    traj.mu[1] = f64::NEG_INFINITY;
    traj.integrator[2] = f64::from_bits(0x7ff8_0000_dead_beef);
    let (_, bytes) = write_run_to(Vec::new(), &traj, &info, with(Encoding::Cdr)).unwrap();
    let (back, _) = read_run_bytes(&bytes).unwrap();
    assert_eq!(back.mu[..2], [f64::INFINITY, f64::NEG_INFINITY]);
    assert_eq!(back.integrator[2].to_bits(), 0x7ff8_0000_dead_beef);
    let (_, bytes) = write_run_to(Vec::new(), &traj, &info, with(Encoding::Json)).unwrap();
    let (back, _) = read_run_bytes(&bytes).unwrap();
    assert!(back.mu[0].is_nan() && back.mu[1].is_nan(), "JSON has no infinity: it reads back as NaN");
}

#[test]
fn each_topic_has_one_message_per_sample_at_simulation_time() {
    for encoding in Encoding::ALL {
        each_topic_at_simulation_time(encoding);
    }
}

fn each_topic_at_simulation_time(encoding: Encoding) {
    let (traj, info) = real_run(ControllerKind::SmcSat, ScenarioKind::Tracking, 2.0, 3);
    let opts = WriterOptions { chunk_bytes: 16 * 1024, ..with(encoding) };
    let (stats, bytes) = write_run_to(Vec::new(), &traj, &info, opts).unwrap();
    assert!(stats.chunks > 10, "small chunks expected, got {}", stats.chunks);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(stats.chunks as usize, summary.chunk_indexes.len());
    assert_eq!(stats.messages, summary.stats.as_ref().unwrap().message_count);
    assert_eq!(stats.bytes as usize, bytes.len());
    let n = traj.len();
    let mut per_topic: HashMap<String, Vec<(u32, u64)>> = HashMap::new();
    let mut attitude: Vec<AttitudeMsg> = Vec::new();
    let mut tf = Vec::new();
    for m in MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, encoding.name());
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, encoding.schema_encoding());
        per_topic.entry(m.channel.topic.clone()).or_default().push((m.sequence, m.log_time));
        match m.channel.topic.as_str() {
            TOPIC_ATTITUDE => attitude.push(match encoding {
                Encoding::Json => serde_json::from_slice(&m.data).unwrap(),
                Encoding::Cdr => AttitudeMsg::decode(&m.data).unwrap(),
            }),
            TOPIC_TF => {
                let f: FrameTransform = match encoding {
                    Encoding::Json => {
                        assert_eq!(schema.name, "foxglove.FrameTransform");
                        serde_json::from_slice(&m.data).unwrap()
                    }
                    Encoding::Cdr => {
                        assert_eq!(schema.name, "foxglove_msgs/msg/FrameTransform");
                        FrameTransform::decode(&m.data).unwrap()
                    }
                };
                assert_eq!(f.timestamp.to_ns(), m.log_time);
                tf.push(f.rotation);
            }
            _ => {}
        }
    }
    for topic in [TOPIC_ATTITUDE, TOPIC_CONTROL, TOPIC_TF] {
        let v = &per_topic[topic];
        assert_eq!(v.len(), n, "{topic}");
        for (k, (seq, log_time)) in v.iter().enumerate() {
            assert_eq!(*seq as usize, k, "{topic}");
            assert_eq!(*log_time, (traj.t[k] * 1e9).round() as u64, "{topic}");
        }
    }
    assert_eq!(per_topic[TOPIC_METRICS].len(), 1);
    assert_eq!(per_topic[TOPIC_METRICS][0].1, (n as f64 * info.dt * 1e9).round() as u64);
    // The quaternion is the rotation Rz(ψ)·Ry(θ)·Rx(φ) of the logged angles.
    let mut max_err: f64 = 0.0;
    for (a, q) in attitude.iter().zip(&tf) {
        let r = matrix_zyx(a.state.roll, a.state.pitch, a.state.yaw);
        let m = matrix_of(&Quat { x: q.x, y: q.y, z: q.z, w: q.w });
        for i in 0..3 {
            for j in 0..3 {
                max_err = max_err.max((r[i][j] - m[i][j]).abs());
            }
        }
        assert!(q.w >= 0.0);
        assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
    }
    assert!(max_err < 1e-12, "{max_err}");
}

#[test]
fn schemas_and_channels_are_written_once() {
    let (traj, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 1.0, 0);
    let opts = WriterOptions { chunk_bytes: 8 * 1024, ..WriterOptions::default() };
    let (_, bytes) = write_run_to(Vec::new(), &traj, &info, opts).unwrap();
    let mut schemas = 0;
    let mut channels = 0;
    let mut in_data = true;
    for r in mcap::read::ChunkFlattener::new(&bytes).unwrap() {
        match r.unwrap() {
            mcap::records::Record::DataEnd(_) => in_data = false,
            mcap::records::Record::Schema { .. } if in_data => schemas += 1,
            mcap::records::Record::Channel(_) if in_data => channels += 1,
            _ => {}
        }
    }
    // Five schemas (the actuators' among them), four channels on the nominal plant.
    assert_eq!((schemas, channels), (5, 4));
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for ci in &summary.chunk_indexes {
        assert_eq!(ci.compression, "zstd");
    }
    let meta = &summary.metadata_indexes;
    assert_eq!(meta.len(), 1);
    assert_eq!(meta[0].name, "qtra.run");
    let m = mcap::read::metadata(&bytes, &meta[0]).unwrap();
    assert_eq!(m.metadata["controller"], "smc");
    assert_eq!(m.metadata["gains.c"], serde_json::to_string(info.gain("c").unwrap()).unwrap());
}

#[test]
fn message_indexes_point_at_their_messages_and_the_summary_crc_holds() {
    let (traj, info) = run_on(PlantKind::RigidBody, ControllerKind::Annsmc, ScenarioKind::Noise, 1.0, 5);
    for encoding in Encoding::ALL {
        let opts = WriterOptions { chunk_bytes: 32 * 1024, ..with(encoding) };
        let (_, bytes) = write_run_to(Vec::new(), &traj, &info, opts).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert!(summary.chunk_indexes.len() > 3);
        let mut indexed = 0;
        for ci in &summary.chunk_indexes {
            assert_eq!(ci.compression, "zstd");
            for (channel, entries) in summary.read_message_indexes(&bytes, ci).unwrap() {
                for e in entries {
                    let m = summary.seek_message(&bytes, ci, &e).unwrap();
                    assert_eq!((m.channel.id, m.log_time), (channel.id, e.log_time));
                    indexed += 1;
                }
            }
        }
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(indexed as u64, stats.message_count);
        assert_eq!(stats.message_count, 4 * traj.len() as u64 + 1);
        // Footer: the summary CRC covers the summary and the footer up to the CRC.
        let footer = mcap::read::footer(&bytes).unwrap();
        let crc_end = bytes.len() - mcap::MAGIC.len() - 4;
        assert_eq!(footer.summary_crc, crc32fast::hash(&bytes[footer.summary_start as usize..crc_end]));
    }
}
