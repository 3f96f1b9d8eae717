use clap::Parser;

/// Counts heap use, so `cesta bench` can report each run's peak memory.
#[global_allocator]
static ALLOCATOR: cesta::app::bench::CountingAllocator = cesta::app::bench::CountingAllocator;

fn main() {
    // Output piped into `head` and the like: end quietly when the reader goes away, as command-line
    // tools do, instead of panicking on the failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default action of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cesta::app::bench::tune_allocator();
    let cli = cesta::app::cli::Cli::parse();
    std::process::exit(cesta::app::cli::run(cli));
}
