use clap::Parser;

/// Counts heap use, so `cesta bench` can report each run's peak memory.
#[global_allocator]
static ALLOCATOR: cesta::bench::CountingAllocator = cesta::bench::CountingAllocator;

fn main() {
    let cli = cesta::cli::Cli::parse();
    std::process::exit(cesta::cli::run(cli));
}
