//! Bad input: every error names the offending argument.

use super::super::{
    absolute_to_relative, torque_relative_to_absolute, Algorithm, ChainWorkspace, FreeArm, Linearizer, PlanarChain,
};
use super::ALGORITHMS;
use crate::error::CoreError;
use crate::integrate::system::OdeSystem;

fn arg_of<T: std::fmt::Debug>(r: crate::Result<T>) -> String {
    match r {
        Err(CoreError::InvalidArgument { arg, .. }) => arg,
        other => panic!("expected an InvalidArgument error, got {other:?}"),
    }
}

#[test]
fn bad_chains_are_rejected_naming_the_argument() {
    let nan = f64::NAN;
    assert_eq!(arg_of(PlanarChain::new(vec![], vec![])), "masses");
    assert_eq!(arg_of(PlanarChain::new(vec![1.0, 2.0], vec![1.0])), "lengths");
    assert_eq!(arg_of(PlanarChain::new(vec![1.0], vec![1.0, 2.0])), "lengths");
    assert_eq!(arg_of(PlanarChain::new(vec![1.0, 0.0], vec![1.0, 1.0])), "masses");
    assert_eq!(arg_of(PlanarChain::new(vec![1.0, -2.0], vec![1.0, 1.0])), "masses");
    assert_eq!(arg_of(PlanarChain::new(vec![nan], vec![1.0])), "masses");
    assert_eq!(arg_of(PlanarChain::new(vec![f64::INFINITY], vec![1.0])), "masses");
    assert_eq!(arg_of(PlanarChain::new(vec![1.0], vec![0.0])), "lengths");
    assert_eq!(arg_of(PlanarChain::new(vec![1.0], vec![nan])), "lengths");
    assert_eq!(arg_of(PlanarChain::with_gravity(vec![1.0], vec![1.0], nan)), "g");
    let msg = PlanarChain::new(vec![1.0, -2.0], vec![1.0, 1.0]).unwrap_err().to_string();
    assert!(msg.contains("masses") && msg.contains("entry 1"), "{msg}");
    // zero and negative gravity are allowed
    assert_eq!(PlanarChain::with_gravity(vec![1.0], vec![1.0], 0.0).unwrap().g(), 0.0);
    assert_eq!(PlanarChain::new(vec![1.0], vec![1.0]).unwrap().g(), 9.81);
}

#[test]
fn wrong_slice_lengths_are_rejected() {
    let chain = PlanarChain::new(vec![1.0, 1.0], vec![1.0, 1.0]).unwrap();
    let mut ws = ChainWorkspace::new(2);
    let (two, three) = ([0.1, 0.2], [0.1, 0.2, 0.3]);
    let mut out2 = [0.0; 2];
    let mut out3 = [0.0; 3];
    for alg in ALGORITHMS {
        assert_eq!(arg_of(chain.forward_dynamics(&three, &two, &two, &mut out2, alg, &mut ws)), "theta");
        assert_eq!(arg_of(chain.forward_dynamics(&two, &three, &two, &mut out2, alg, &mut ws)), "dtheta");
        assert_eq!(arg_of(chain.forward_dynamics(&two, &two, &three, &mut out2, alg, &mut ws)), "tau");
        assert_eq!(arg_of(chain.forward_dynamics(&two, &two, &two, &mut out3, alg, &mut ws)), "ddtheta");
    }
    assert_eq!(arg_of(chain.inverse_dynamics(&two, &two, &three, &mut out2, &mut ws)), "ddtheta");
    assert_eq!(arg_of(chain.mass_matrix(&two, &mut out3, &mut ws)), "mass matrix");
    assert_eq!(arg_of(chain.bias(&two, &two, &mut out3, &mut ws)), "bias");
    assert_eq!(arg_of(chain.gravity(&three, &mut out2)), "theta");
    assert_eq!(arg_of(chain.energy(&two, &three)), "dtheta");
    assert_eq!(arg_of(chain.positions(&two, &mut [[0.0; 2]; 3])), "positions");
    assert_eq!(arg_of(absolute_to_relative(&two, &mut out3)), "rel");
    assert_eq!(arg_of(torque_relative_to_absolute(&two, &mut out3)), "tau_abs");
}

#[test]
fn bad_arm_and_linearizer_input_is_rejected() {
    let chain = PlanarChain::new(vec![1.0, 1.0], vec![1.0, 1.0]).unwrap();
    assert_eq!(arg_of(FreeArm::new(chain.clone(), vec![0.0])), "tau");
    assert_eq!(arg_of(FreeArm::new(chain.clone(), vec![0.0, f64::NAN])), "tau");
    let mut arm = FreeArm::new(chain.clone(), vec![0.0, 0.0]).unwrap();
    assert_eq!(arm.dim(), 4);
    assert_eq!(arg_of(arm.rhs(0.0, &[0.0; 3], &mut [0.0; 4])), "y");
    let mut lin = Linearizer::new(chain);
    let (mut f, mut jv) = ([0.0; 4], [0.0; 4]);
    assert_eq!(arg_of(lin.jvp(&[0.0; 4], &[0.0; 2], &[0.0; 3], None, &mut f, &mut jv)), "dy");
    assert_eq!(arg_of(lin.jvp(&[0.0; 4], &[0.0; 2], &[0.0; 4], Some(&[0.0]), &mut f, &mut jv)), "dtau");
    assert_eq!(arg_of(lin.state_jacobian(&[0.0; 4], &[0.0; 2], &mut [0.0; 8])), "jac");
}

#[test]
fn non_finite_state_fails_the_cholesky_route() {
    let chain = PlanarChain::new(vec![1.0, 1.0], vec![1.0, 1.0]).unwrap();
    let mut dd = [0.0; 2];
    let r = chain.forward_dynamics(
        &[f64::NAN, 0.0],
        &[0.0; 2],
        &[0.0; 2],
        &mut dd,
        Algorithm::MassMatrix,
        &mut ChainWorkspace::new(2),
    );
    assert_eq!(arg_of(r), "theta");
    // the recursion has no pivot test: NaN in, NaN out (the driver stops on non-finite states)
    chain
        .forward_dynamics(
            &[f64::NAN, 0.0],
            &[0.0; 2],
            &[0.0; 2],
            &mut dd,
            Algorithm::ArticulatedBody,
            &mut ChainWorkspace::new(2),
        )
        .unwrap();
    assert!(dd.iter().any(|x| x.is_nan()));
}
