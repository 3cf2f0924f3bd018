use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 { let n = LIVE.fetch_add(l.size(), Relaxed) + l.size(); PEAK.fetch_max(n, Relaxed); System.alloc(l) }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) { LIVE.fetch_sub(l.size(), Relaxed); System.dealloc(p, l) }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 { if new > l.size() { let n = LIVE.fetch_add(new - l.size(), Relaxed) + new - l.size(); PEAK.fetch_max(n, Relaxed); } else { LIVE.fetch_sub(l.size() - new, Relaxed); } System.realloc(p, l, new) }
}
#[global_allocator]
static A: Counting = Counting;
fn live() -> String { format!("live {:.1} peak {:.1}", LIVE.load(Relaxed) as f64 / 1048576.0, PEAK.load(Relaxed) as f64 / 1048576.0) }
// temporary: RSS over steps
use protoimpact_engine::{sample, NeighbourCount, Params, Polytrope, Simulation};
fn rss_mib() -> f64 { let s = std::fs::read_to_string("/proc/self/statm").unwrap(); let p: f64 = s.split_whitespace().nth(1).unwrap().parse().unwrap(); p * 4096.0 / 1048576.0 }
fn hwm_mib() -> f64 { let s = std::fs::read_to_string("/proc/self/status").unwrap(); let l = s.lines().find(|l| l.starts_with("VmHWM")).unwrap(); l.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap() / 1024.0 }
extern "C" { fn malloc_trim(pad: usize) -> i32; }
fn main() {
    let trim = std::env::var_os("TRIM").is_some();
    let n: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(21200);
    let mut params = Params::default();
    params.sph.count = NeighbourCount::Within2H; params.sph.n_sph = 32.0;
    let parts = sample::two_spheres(n, 32.0, 2.0, 1);
    println!("sample: rss {:.1} hwm {:.1}", rss_mib(), hwm_mib());
    let mut sim = Simulation::new(parts, params, Box::new(Polytrope::new(2.0, 4.0).unwrap()), 0.0).unwrap();
    println!("new: rss {:.1} hwm {:.1}", rss_mib(), hwm_mib());
    for i in 0..400 { sim.step(5e-3).unwrap(); if trim { let t0 = std::time::Instant::now(); unsafe { malloc_trim(0); } if i % 50 == 49 { println!("trim {:.3} ms", t0.elapsed().as_secs_f64() * 1e3); } } if i % 50 == 49 { let (u, h) = sim.list_bytes(); println!("step {:3} hydro {:4}: rss {:.1} hwm {:.1} lists used {:.1} held {:.1} {}", i + 1, sim.steps, rss_mib(), hwm_mib(), u as f64 / 1048576.0, h as f64 / 1048576.0, live()); } }
}
