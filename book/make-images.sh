#!/usr/bin/env bash
# Regenerates every image of the book. Run from the repository root: bash book/make-images.sh
# Each command is the one printed beside its picture in book/src/.
set -e
mkdir -p book/src/images
cargo run --release -- render scenes/cornell-box.toml --algo pt --spp 256 --out book/src/images/ch01-pt.png
cargo run --release -- render scenes/cornell-box.toml --algo lt --spp 256 --out book/src/images/ch02-lt.png
cargo run --release -- render scenes/cornell-large-glass-point.toml --algo pt --spp 256 --out book/src/images/quiz1-pt.png
cargo run --release -- render scenes/cornell-large-glass-point.toml --algo lt --spp 256 --out book/src/images/quiz1-lt.png
cargo run --release -- render scenes/pool-caustic.toml --algo pt --spp 64 --out book/src/images/pool-pt.png
cargo run --release -- render scenes/cornell-box.toml --algo bdpt --spp 64 --out book/src/images/ch03-bdpt.png
cargo run --release -- techniques scenes/cornell-box.toml --spp 64 --out book/src/images/ch03-techniques.png
cargo run --release -- render scenes/cornell-large-glass-point.toml --algo bdpt --spp 256 --out book/src/images/quiz1-bdpt.png
cargo run --release -- render scenes/pool-caustic.toml --algo bdpt --spp 64 --out book/src/images/pool-bdpt.png
cargo run --release -- render scenes/cornell-box.toml --algo pm-direct --spp 4 --out book/src/images/ch06-pm-direct.png
cargo run --release -- render scenes/cornell-box.toml --algo pm-direct --spp 4 --photons 2000000 --k 200 --out book/src/images/ch06-pm-direct-2M.png
cargo run --release -- render scenes/cornell-box.toml --algo pm --spp 4 --gather-rays 32 --precompute --out book/src/images/ch07-pm.png
cargo run --release -- render scenes/pool-caustic.toml --algo pm --spp 4 --gather-rays 16 --caustic-photons 500000 --precompute --out book/src/images/pool-pm.png
cargo run --release -- render scenes/cornell-box.toml --algo pm-direct --spp 4 --caustic-map --out book/src/images/ch06-caustic-map.png
cargo run --release -- render scenes/cornell-box.toml --algo ppm --spp 32 --out book/src/images/ch08-ppm.png
cargo run --release -- render scenes/pool-caustic.toml --algo vcm --spp 64 --merge-radius 0.01 --out book/src/images/pool-vcm.png
cargo run --release -- render scenes/cornell-large-glass-point.toml --algo vcm --spp 64 --out book/src/images/quiz1-vcm.png
cargo run --release -- reference scenes/cornell-small-spheres-point.toml --algo vcm --time 420 --out ref-point.exr
cargo run --release -- montage scenes/cornell-small-spheres-point.toml --algos pm-direct,pm,bpm --time 20 --reference ref-point.exr --out book/src/images/ch09-glossy.png
cargo run --release -- montage scenes/cornell-small-spheres-point.toml --algos pt,bdpt,ppm,vcm --time 20 --columns 2 --reference ref-point.exr --out book/src/images/ch10-equal-time.png
cargo run --release -- bench --scenes scenes/cornell-small-spheres-sun.toml,scenes/cornell-large-mirror-ceiling.toml,scenes/cornell-small-spheres-point.toml,scenes/cornell-small-spheres-background.toml,scenes/cornell-large-glass-point.toml,scenes/pool-caustic.toml --algos pt,lt,bdpt,ppm,bpm,vcm --time 10 --reference-time 120 --resolution 256x256 --out book/src/images/bench
# The diagrams of what the renderer traced (cesta diagram), one or more per chapter.
mkdir -p book/src/images/diagrams
cargo run --release -- diagram scenes/cornell-box.toml --kind paths --algo pt --paths 4 --out book/src/images/diagrams/ch01-pt-paths.png
cargo run --release -- diagram scenes/cornell-large-glass-point.toml --kind paths --algo lt --paths 8 --out book/src/images/diagrams/ch02-lt-paths.png
cargo run --release -- diagram scenes/cornell-box.toml --kind paths --out book/src/images/diagrams/ch03-bdpt-paths.png
cargo run --release -- diagram scenes/cornell-box.toml --kind techniques --out book/src/images/diagrams/ch03-techniques.png
cargo run --release -- diagram scenes/pool-caustic.toml --kind paths --paths 3 --out book/src/images/diagrams/pool-bdpt-paths.png
cargo run --release -- diagram scenes/pool-caustic.toml --kind photons --view top --photons 3000 --out book/src/images/diagrams/ch04-pool-photons.png
cargo run --release -- diagram scenes/cornell-box.toml --kind kdtree --out book/src/images/diagrams/ch05-kdtree.png
cargo run --release -- diagram scenes/cornell-box.toml --kind knn --pixel 100,420 --out book/src/images/diagrams/ch06-knn.png
cargo run --release -- diagram scenes/cornell-box.toml --kind photons --view side --out book/src/images/diagrams/ch07-photons.png
cargo run --release -- diagram scenes/cornell-box.toml --kind ppm --out book/src/images/diagrams/ch08-ppm.png
cargo run --release -- diagram scenes/cornell-small-spheres-point.toml --kind vcm --algo bpm --size 900 --out book/src/images/diagrams/ch09-bpm.png
cargo run --release -- diagram scenes/cornell-small-spheres-point.toml --kind vcm --size 900 --out book/src/images/diagrams/ch10-vcm.png
