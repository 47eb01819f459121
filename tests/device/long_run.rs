//! A thousand frames with resizes and technique switches: device memory
//! returns to its steady value, host memory does not grow, and nothing is
//! left alive at shutdown. Its own test binary, so the resident-memory
//! reading is not shared with other tests running beside it.

use crate::common::*;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;

/// Resident host memory of this process, in bytes (Linux).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

#[test]
fn a_thousand_frames_with_resizes_and_switches_hold_memory_steady_and_leak_nothing() {
    const SIZES: [(u32, u32); 4] = [(64, 48), (40, 30), (72, 40), (33, 17)];
    const FRAMES: u32 = 1000;
    const CYCLE: u32 = 50 * SIZES.len() as u32;
    let log;
    let mut device_bytes = Vec::new();
    let mut host_bytes = Vec::new();
    {
        let gpu = gpu();
        log = gpu.validation_log();
        let t = Techniques::new(&gpu);
        let scene = TestScene::new(3);
        let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
        let mut engine_images: Option<(Image, Image, Camera)> = None;
        for frame in 0..FRAMES {
            if frame % 50 == 0 {
                // A resize: the engine waits for its frames, then replaces
                // its depth and output images.
                ex.wait_idle().unwrap();
                if frame % CYCLE == 0 && frame > 0 {
                    // Back at the first size and technique: what is bound now
                    // must match every earlier cycle's.
                    device_bytes.push(
                        gpu.lock_allocator()
                            .unwrap()
                            .generate_report()
                            .total_allocated_bytes,
                    );
                    host_bytes.push(resident_bytes());
                }
                let (w, h) = SIZES[(frame / 50) as usize % SIZES.len()];
                let camera = test_camera(w, h);
                let (hw, _) = scene.render(&camera, w, h);
                drop(engine_images.take());
                engine_images = Some((d32_depth(&gpu, &hw, w, h), r16f_output(&gpu, w, h), camera));
            }
            let (depth, out, camera) = engine_images.as_ref().unwrap();
            let name = NAMES[(frame / 10) as usize % NAMES.len()];
            let mut g = FrameGraph::new();
            let inputs = depth_only_inputs(&mut g, depth, out, *camera, frame);
            let o = t.add(&mut g, &inputs, &name.default_settings()).unwrap();
            export_for_readback(&mut g, o);
            ex.execute(g).unwrap();
        }
        ex.wait_idle().unwrap();
        assert_clean(&gpu);
    }
    // Everything vkao made is gone: the layer's leak report at device and
    // instance destruction is empty.
    let report = log.report();
    assert!(report.is_clean(), "after shutdown:\n{report}");
    assert_eq!(
        device_bytes.len(),
        (FRAMES / CYCLE - 1) as usize + usize::from(FRAMES % CYCLE != 0)
    );
    assert!(
        device_bytes.windows(2).all(|p| p[0] == p[1]),
        "device memory at the same size and technique drifts: {device_bytes:?}"
    );
    let growth = host_bytes.last().unwrap().saturating_sub(host_bytes[0]);
    eprintln!("device bytes per cycle {device_bytes:?}; resident host bytes {host_bytes:?}");
    assert!(
        growth < 16 << 20,
        "host memory grew by {} KiB over {} frames: {host_bytes:?}",
        growth >> 10,
        FRAMES - CYCLE
    );
}
