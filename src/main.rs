fn main() {
    println!("shimmy: under construction");
}
