"""Every numerical tolerance of the test suite, in one place.

Errors are scale-relative unless a name says otherwise: |x − ref| / max(1, |ref|).
Other areas append their constants below under their own heading.
"""

# --- foundation (algebra, quaternion, bridge conversions) -------------------------------
#: round-off level of one exact formula in float64
EXACT = 1e-13
#: cross-checks against Pinocchio on poses, twists, forces (issue 2 acceptance)
PINOCCHIO = 1e-12
#: the transference check: dual part vs a Richardson-extrapolated central difference
FINITE_DIFFERENCE = 1e-8
#: group laws over long products / hypothesis inputs of moderate size
GROUP_LAW = 1e-11

# --- tangent operators, twists and integrators (issue 4) ---------------------------------
#: dcay·dcay⁻¹ = I, dexp·dexp⁻¹ = I, transposes and inverses of closed forms
TANGENT_IDENTITY = 1e-12
#: an integrator's constraint (unit dual quaternion / orthogonal dual tensor) over a long run
INTEGRATION_CONSTRAINT = 1e-12
#: final poses of one time-varying twist integrated in every form, against each other
INTEGRATION_CROSS_FORM = 1e-9
#: final pose against an exact solution / Pinocchio's placement
INTEGRATION_FINAL_POSE = 1e-8
#: measured convergence order of RK4 must lie within 4 ± this
RK4_ORDER_SLACK = 0.2

# --- Cayley-n, the caym family, composition (issue 3) -----------------------------------------
#: issue-3 acceptance: max pose error of forward∘inverse (auto / principal; all branches / κ)
CAYLEY_POSE = 1e-12
#: issue-3 acceptance: relative coordinate error max|Δv|/max|v| (inverse∘forward, vs truth) / κ
CAYLEY_COORDINATE = 1e-10
#: a closed form of the paper (Eq. 92–123, §7) against the general evaluation
CAYLEY_CLOSED_FORM = 1e-13
#: members whose chart is itself ill-conditioned somewhere in its domain (sin family near
#: ‖v‖ → 1: the pose error of forward∘inverse is then ≈ ε·κ with κ = 1/margin)
CAYLEY_MEMBER_POSE = 1e-11

# --- robot kinematics: FK, twists, Jacobians, validate (issue 5) ------------------------
#: placements of joints and frames against Pinocchio (issue 5 acceptance)
FK_PLACEMENT = 1e-12
#: twists and Jacobians against Pinocchio (issue 5 acceptance)
FK_VELOCITY = 1e-11
#: a batched result against the loop of single configurations (BLAS blocking may differ)
FK_BATCH = 1e-14
#: central differences (step 1e-6) of placements / Cayley coordinates vs twists, Jacobians, rates
FK_FINITE_DIFFERENCE = 1e-7

# --- viz: meshcat views, animation, static HTML, browser pixels (issue 6) -----------------
#: transforms passed to meshcat unchanged (float64 lists)
VIZ_EXACT = 1e-12
#: a 4x4 rebuilt from an animation's position + quaternion keys
VIZ_ANIMATION = 1e-9
#: mesh vertices, which meshcat packs as float32
VIZ_FLOAT32 = 1e-5
#: the end-effector pose integrated in Cayley-n coordinates (RK4, automatic steps of at most
#: 0.02 rad; measured 2e-10 .. 5e-9) against dual FK / Pinocchio at the key frames
VIZ_CAYLEY_INTEGRATION = 1e-6
#: v(t) of a joint trajectory against a central difference (step 1e-5) of q(t)
VIZ_TRAJECTORY_FD = 1e-7
#: seconds a meshcat server child may take to notice that its parent died (watchdog 0.5 s)
VIZ_PARENT_DEATH_GRACE = 10.0
#: a pixel "differs" when a channel changes by more than this (0..255)
VIZ_PIXEL_DELTA = 24
#: the robot covers at least this fraction of the image (panda dual view: measured 0.024)
VIZ_ROBOT_FRACTION = 0.015
#: the overlays change at least this fraction of the image (panda dual view: measured 0.012)
VIZ_OVERLAY_FRACTION = 0.006
#: the Pinocchio ghost (translucent, over the robot) changes at least this fraction
#: (measured 0.021)
VIZ_GHOST_FRACTION = 0.005
#: pixels of an overlay's hue that must be present (measured 150 .. 1200 per overlay)
VIZ_MIN_HUE_PIXELS = 50
#: at most this many pixels of an overlay hue where no overlay is drawn (measured 0 .. 1)
VIZ_MAX_STRAY_HUE_PIXELS = 10
#: two renderings of the same scene differ by at most this fraction
VIZ_SAME_SCENE_FRACTION = 0.002
#: the robot moving between the first and the last key frame
VIZ_ANIMATION_FRACTION = 0.01

# --- fast kernels (issue 7) ------------------------------------------------------------------
#: compiled FK kernel against the numpy reference (scale-relative, issue 7 acceptance)
KERNEL_REFERENCE = 1e-14
#: quantities that the reference's own numpy code derives from the kernel's outputs (world
#: twists, frame placements, Jacobians, compared absolutely): lever arms of a few metres
#: amplify the kernel's ≤ 1e-14 differences (a frame Jacobian of all_joints: 1.1e-14)
KERNEL_REFERENCE_DERIVED = 10 * KERNEL_REFERENCE
#: the kernels' vectorised sincos against 80-bit sin/cos, in ulp (measured ≤ 1.5)
FAST_SINCOS_ULP = 2.0
#: the kernels' vectorised atan2 on the first quadrant, in ulp (measured ≤ 2.7)
FAST_ATAN2_ULP = 3.0
#: fast Cayley-n conversions against the reference (scale-relative)
CAYLEY_FAST_REFERENCE = 1e-14
#: the same for poses off the unit set by less than the unit tolerance (1e-9): the two codes
#: differ to first order in the defect there (measured 2.9e-10 at a defect of 3e-10)
CAYLEY_FAST_NEAR_UNIT = 1e-8
#: fast tangent operators (dualkin.kinematics.fast) against the numpy reference
#: (scale-relative); near the reference's singular sets and for shadow coordinates times the
#: condition number κ of the reference's own evaluation (tests/test_fast_tangent.py)
TANGENT_FAST_REFERENCE = 1e-14

# --- framed views (tests/test_viz_framing.py, issue 18's acceptance) ---------------------
#: the robot's pixel bounding box spans at least this fraction of the image width or height
VIZ_FRAME_SPAN = 0.45
#: of the image rows that show ground grid, at least this fraction lie below the robot's centre
VIZ_FRAME_GRID_BELOW = 0.40
#: a row "shows grid" when at least this many of its pixels differ with the grid hidden
VIZ_FRAME_GRID_ROW_PIXELS = 3

# --- conditioning of shadow branches (tests/test_cayley_conditioning.py, issue 18) ----------
#: cayley_condition's estimated round-trip error against the observed one (max over 48 poses
#: per distance): within this factor either way (measured ratios 0.3 … 3.1)
CONDITION_ESTIMATE_FACTOR = 10.0
#: the warned κ and error, and cayley_condition's, against the closed form n|sin 2β|·axis
#: distance (the float64 coordinates pin ‖p‖ itself only to ε κ ≲ 1e-3)
CONDITION_FORMULA = 1e-2

# --- inverse kinematics (tests/test_ik.py, issue 17) -----------------------------------------
#: the acceptance's success threshold: pose error by Pinocchio's FK (m and rad)
IK_POSE = 1e-9
#: dualkin.ik's own error of q against the one Pinocchio's FK gives (both near 1e-10)
IK_ERROR_AGREEMENT = 1e-12
#: q ⊕ dq against pin.integrate (the poses of every joint, and pin.difference)
IK_INTEGRATE = 1e-12
#: the residual's Jacobian against Richardson-extrapolated central differences of the
#: residual along q ⊕ t·δ (scale-relative; measured ≤ 2e-9 at h = 1e-3)
IK_JACOBIAN_FD = 1e-7
#: the least success rate the small test batches must reach (restarts = 5); the benchmark
#: (benchmarks/ik.py) measures the real rates at N = 10⁴
IK_TEST_SUCCESS = 0.9
#: the compiled step (Cholesky) against the numpy one (LU) for λ ≥ 1e-4 (condition ≤ 1e5;
#: measured 1.7e-11, scale-relative)
IK_STEP_KERNEL = 1e-10
#: a flip keeps the frame's rotation to this (the detection threshold of dualkin.ik.flips):
#: ur5's URDF writes its right angles as 1.570796325, so its flips hold to ≈ 2e-11 only
IK_FLIP_ROTATION = 1e-9
