//! The `robofly` command line.
fn main() {
    println!("robofly (in progress)");
}
