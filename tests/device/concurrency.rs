//! Three threads, each with its own executor in split lanes and its own AO
//! nodes, render on one shared `Gpu` while switching techniques: validation
//! (thread-safety and synchronization checks on) stays silent, and every
//! image matches what the same work gives on one thread. The `Gpu`'s shared
//! parts (queues, allocator, pipeline cache, shader counts) are what this
//! exercises. Its own binary, so no other test's instance runs beside it.

use crate::common::*;
use vkao::exec::*;
use vkao::graph::*;

const THREADS: usize = 3;
const FRAMES: u32 = 120;
/// Frames per technique before the next one; the last frame of each block
/// is read back.
const BLOCK: u32 = 10;

/// One thread's frames: its own scene, size and nodes. Returns the image
/// read back at the end of each block.
fn render(gpu: &vkao::Gpu, thread: usize) -> Vec<Vec<u8>> {
    let (w, h) = [(48, 32), (40, 30), (33, 17)][thread];
    let t = Techniques::new(gpu);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(10 + thread as u64).render(&camera, w, h);
    let depth = d32_depth(gpu, &hw, w, h);
    let out = r16f_output(gpu, w, h);
    let mut ex = GraphExecutor::new(gpu, LaneMode::Split).unwrap();
    let mut images = Vec::new();
    for frame in 0..FRAMES {
        // Each thread walks the techniques from a different start, so the
        // threads run different shaders at the same time.
        let name = NAMES[(thread + (frame / BLOCK) as usize) % NAMES.len()];
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, frame);
        let o = t.add(&mut g, &inputs, &name.default_settings()).unwrap();
        export_for_readback(&mut g, o);
        ex.execute(g).unwrap();
        if frame % BLOCK == BLOCK - 1 {
            ex.wait_idle().unwrap();
            images.push(out.download(Access::TransferSrc).unwrap());
        }
    }
    ex.wait_idle().unwrap();
    images
}

#[test]
fn three_threads_on_one_gpu_run_clean_and_match_one_thread() {
    let gpu = gpu();
    let alone: Vec<Vec<Vec<u8>>> = (0..THREADS).map(|i| render(&gpu, i)).collect();
    assert_clean(&gpu);
    let together: Vec<Vec<Vec<u8>>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..THREADS)
            .map(|i| {
                let gpu = gpu.clone();
                s.spawn(move || render(&gpu, i))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_clean(&gpu);
    for (i, (a, b)) in alone.iter().zip(&together).enumerate() {
        assert_eq!(a.len(), (FRAMES / BLOCK) as usize);
        for (block, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                x == y,
                "thread {i}, block {block} ({}): the image differs from the single-threaded run",
                NAMES[(i + block) % NAMES.len()]
            );
        }
    }
    // The images are not all the same (a broken readback would be).
    assert!(alone[0].iter().any(|img| img != &alone[0][0]));
}

#[test]
fn contexts_made_and_dropped_beside_a_rendering_thread_stay_clean() {
    // What the suite does when its tests run in parallel: one thread renders
    // split-lane frames while another makes and drops whole validated
    // contexts (instance, device, messenger, allocator). The layer crashed
    // inside itself in that situation twice in about fifteen parallel runs.
    let gpu = gpu();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let made = std::thread::scope(|s| {
        let churn = s.spawn(|| {
            let mut made = 0u32;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) && made < 60 {
                let other = crate::common::gpu();
                let t = Techniques::new(&other);
                drop(t);
                assert_clean(&other);
                drop(other);
                made += 1;
            }
            made
        });
        let images = render(&gpu, 0);
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        assert_eq!(images.len(), (FRAMES / BLOCK) as usize);
        churn.join().unwrap()
    });
    assert!(made > 0);
    assert_clean(&gpu);
}
