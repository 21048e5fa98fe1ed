use brb::model::Model;
use brb::rapier::prelude::*;
use brb::world::World;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let loaded =
        brb::scene::load(std::path::Path::new("scenes/bench-undulating.toml"), &args).unwrap();
    let m = Model::compile(&loaded).unwrap();
    let mut w = World::build(&m, Pose::IDENTITY).unwrap();
    w.physics.integration_parameters.dt = 0.0;
    w.physics.step();
    for (name, h) in [
        ("crank", w.crank),
        ("rod", w.rod),
        ("slider", w.slider),
        ("wb", w.sides[0].wing_base),
        ("wall", w.sides[0].wall),
        ("wing", w.sides[0].wing),
    ] {
        let rb = &w.physics.bodies[h];
        println!(
            "{name}: mass {:e} inertia {:?} com {:?} type {:?}",
            rb.mass(),
            rb.mass_properties().local_mprops.principal_inertia(),
            rb.mass_properties().local_mprops.local_com,
            rb.body_type()
        );
    }
}
