//! Prints the quick measurements: `cargo run --release -p ucm-bench --example quick`.

#[global_allocator]
static A: ucm_bench::alloc::Counting = ucm_bench::alloc::Counting;

fn main() {
    let r = ucm_bench::quick();
    println!("{r:#?}");
}
