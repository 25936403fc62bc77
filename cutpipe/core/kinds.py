"""Every artifact kind and version cutpipe writes or reads, declared once.

The single source of the table layouts (Arrow field lists with unit and frame
per field) and of the npz arrays of each kind. A new kind or a new version of
a kind is added here; readers refuse any kind or version that is not listed
(:data:`READABLE_VERSIONS`). ``schemas/`` is generated from these
declarations (:mod:`cutpipe.core.schemas`, ``make schemas``).
"""

from __future__ import annotations

from dataclasses import replace

import pyarrow as pa

from cutpipe.core.kinds_vic import VIC_TABLES
from cutpipe.core.spec import F64, I32, I64, STR, ArraySpec, Field, KindSpec, NpzSpec, TableSpec

__all__ = ["KINDS", "OLDER_SPECS", "READABLE_VERSIONS"]


def _pose_fields(frame: str, doc: str) -> tuple[Field, ...]:
    pos = tuple(Field(a, F64, "m", frame, f"{doc}: position {a}") for a in ("x", "y", "z"))
    quat = tuple(
        Field(a, F64, "", frame, f"{doc}: unit quaternion {a} (sign continuous)")
        for a in ("qw", "qx", "qy", "qz")
    )
    return pos + quat


def _wrench_fields(frame: str) -> tuple[Field, ...]:
    forces = tuple(Field(a, F64, "N", frame, f"force {a[1]}") for a in ("fx", "fy", "fz"))
    torques = tuple(Field(a, F64, "N*m", frame, f"torque {a[1]}") for a in ("tx", "ty", "tz"))
    return forces + torques


T_NS = Field("t_ns", I64, "ns", "", "header.stamp of the sample, int64 nanoseconds")

RECORDING_V1 = KindSpec(
    kind="recording",
    version=1,
    doc="One ingested recording (calibration session or demonstration).",
    tables=(
        TableSpec(
            "wrench",
            (T_NS, *_wrench_fields("S"), Field("frame_id", STR, "", "", "header.frame_id")),
            doc="Raw wrench at the sensor, as recorded (frame S).",
            optional=True,
        ),
        TableSpec(
            "flange_pose",
            (T_NS, *_pose_fields("W", "T_world_flange")),
            doc="Robot flange pose T_world_flange (calibration sessions).",
            optional=True,
        ),
        TableSpec(
            "joint_states",
            (
                T_NS,
                Field("name", pa.list_(STR), "", "", "joint names"),
                Field("position", pa.list_(F64), "rad or m", "", "joint positions"),
                Field("velocity", pa.list_(F64), "rad/s or m/s", "", "NaN when not sent"),
                Field("effort", pa.list_(F64), "N*m or N", "", "NaN when not sent"),
            ),
            doc="sensor_msgs/JointState, one row per message.",
            optional=True,
        ),
        TableSpec(
            "camera_info",
            (
                Field("camera", STR, "", "", "cam1 or cam2"),
                Field("width", I32, "px"),
                Field("height", I32, "px"),
                Field("K", pa.list_(F64, 9), "px", "camK", "intrinsic matrix, row major"),
                Field("D", pa.list_(F64), "", "camK", "distortion coefficients (OpenCV order)"),
                Field("distortion_model", STR, "", "", "plumb_bob or rational_polynomial"),
            ),
            doc="One row per camera: the intrinsics used for detection.",
            optional=True,
        ),
        TableSpec(
            "marker_observations",
            (
                T_NS,
                Field("camera", STR, "", "", "cam1 or cam2"),
                Field("detected", pa.bool_(), "", "", "marker found and its pose solved"),
                Field("status", STR, "", "", "ok, no_marker, undecodable or corrupt"),
                *(
                    Field(f"{a}{i}", F64, "px", "image", f"corner {i} {a} (detectMarkers order)")
                    for i in range(4)
                    for a in ("u", "v")
                ),
                *_pose_fields("camK", "T_camK_marker"),
                Field("reproj_px", F64, "px", "image", "RMS corner reprojection error"),
            ),
            doc="One row per camera image; NaN pose and corners when not detected.",
            optional=True,
        ),
    ),
)


def _scalar(name: str, unit: str, doc: str) -> ArraySpec:
    return ArraySpec(name, "float64", (), unit, "", doc, optional=True)


CALIBRATION_V1 = KindSpec(
    kind="calibration",
    version=1,
    doc=(
        "Eye-to-hand calibration of both cameras and the marker, and the gravity/bias "
        "identification of the F/T sensor, from one calibration session. A part that "
        "could not run (no cameras, no wrench) leaves its arrays out; the report says why."
    ),
    tables=(
        TableSpec(
            "static_windows",
            (
                Field("t_start_ns", I64, "ns", "", "start of the static window (trimmed)"),
                Field("t_end_ns", I64, "ns", "", "end of the static window (trimmed)"),
                *_pose_fields("W", "mean T_world_flange in the window"),
                Field("n_cam1", I32, "", "", "marker detections of cam1 in the window"),
                Field("n_cam2", I32, "", "", "marker detections of cam2 in the window"),
                Field("n_wrench", I32, "", "", "wrench samples in the window"),
                Field("used_hand_eye", pa.bool_(), "", "", "used by the eye-to-hand calibration"),
                Field("used_gravity", pa.bool_(), "", "", "used by the gravity identification"),
                Field("used", pa.bool_(), "", "", "used by at least one part"),
                Field("reason", STR, "", "", "ok, or why (a part) rejected the window"),
            ),
            doc="Every static window found in the flange pose stream.",
        ),
    ),
    npz=(
        NpzSpec(
            "calibration",
            (
                *(
                    ArraySpec(n, "float64", (4, 4), "m", f, d, optional=True)
                    for n, f, d in (
                        ("T_world_cam1", "W", "pose of camera 1 in the world (maps cam1 -> W)"),
                        ("T_world_cam2", "W", "pose of camera 2 in the world (maps cam2 -> W)"),
                        ("T_marker_flange", "T", "flange pose in the marker frame"),
                        ("T_flange_sensor", "E", "sensor pose in the flange frame (config)"),
                    )
                ),
                *(
                    a
                    for k in (1, 2)
                    for a in (
                        ArraySpec(
                            f"K{k}", "float64", (3, 3), "px", f"cam{k}", "intrinsics", optional=True
                        ),
                        ArraySpec(
                            f"D{k}",
                            "float64",
                            (-1,),
                            "",
                            f"cam{k}",
                            "distortion coefficients (OpenCV order)",
                            optional=True,
                        ),
                        ArraySpec(
                            f"image_size{k}",
                            "int64",
                            (2,),
                            "px",
                            f"cam{k}",
                            "width, height",
                            optional=True,
                        ),
                    )
                ),
                ArraySpec("force_bias", "float64", (3,), "N", "S", "force bias", optional=True),
                ArraySpec("torque_bias", "float64", (3,), "N*m", "S", "torque bias", optional=True),
                _scalar("mass_kg", "kg", "tool mass below the sensor"),
                ArraySpec(
                    "com_sensor_m", "float64", (3,), "m", "S", "tool centre of mass", optional=True
                ),
                _scalar("reproj_rms_px_cam1", "px", "RMS corner reprojection error, cam1"),
                _scalar("reproj_rms_px_cam2", "px", "RMS corner reprojection error, cam2"),
                _scalar("pose_residual_mm", "mm", "RMS position residual of the AX = ZB loop"),
                _scalar("pose_residual_deg", "deg", "RMS rotation residual of the AX = ZB loop"),
                _scalar("wrench_residual_n", "N", "RMS force residual of the gravity fit"),
                _scalar("wrench_residual_nm", "N*m", "RMS torque residual of the gravity fit"),
                _scalar("heldout_wrench_residual_n", "N", "leave-one-pose-out RMS force error"),
                _scalar("heldout_wrench_residual_nm", "N*m", "leave-one-pose-out RMS torque error"),
                _scalar("condition_number", "", "of the column-scaled gravity design matrix"),
            ),
            doc="The calibration: transforms, intrinsics, sensor bias and tool load, residuals.",
        ),
    ),
)

#: Version 2 adds each camera's clock offset (estimated by calibrate, applied by
#: align); a version-1 calibration reads as offsets of 0.
CALIBRATION_V2 = replace(
    CALIBRATION_V1,
    version=2,
    npz=(
        replace(
            CALIBRATION_V1.npz[0],
            arrays=(
                *CALIBRATION_V1.npz[0].arrays,
                *(
                    _scalar(
                        f"time_offset_s_cam{k}",
                        "s",
                        f"cam{k} stamp minus robot-clock time of its image (align subtracts it)",
                    )
                    for k in (1, 2)
                ),
                _scalar("marker_size_m", "m", "the marker side the transforms are for"),
                _scalar("marker_size_est_m", "m", "the marker side the robot's motion gives"),
                _scalar("marker_size_se_m", "m", "standard error of marker_size_est_m"),
                _scalar(
                    "marker_size_observability",
                    "",
                    "sine between the side's Jacobian column and the transforms' (0: none)",
                ),
                ArraySpec(
                    "T_world_mocap",
                    "float64",
                    (4, 4),
                    "m",
                    "W",
                    "pose of the motion-capture frame M in the world",
                    optional=True,
                ),
                ArraySpec(
                    "T_body_flange",
                    "float64",
                    (4, 4),
                    "m",
                    "B",
                    "flange pose in the frame of the knife's rigid body",
                    optional=True,
                ),
                _scalar("time_offset_s_mocap", "s", "motion-capture stamp minus robot-clock time"),
                _scalar("mocap_noise_m", "m", "motion-capture position noise per axis"),
                _scalar("mocap_noise_rad", "rad", "motion-capture rotation noise per axis"),
                _scalar("mocap_residual_mm", "mm", "RMS position residual of its AX = ZB loop"),
                _scalar("mocap_residual_deg", "deg", "RMS rotation residual of its AX = ZB loop"),
            ),
        ),
    ),
)

#: Every kind this cutpipe reads and writes, by name, at its current version.

_DEMO_FIELDS = (
    T_NS,
    Field("t", F64, "s", "", "time from the start of the (trimmed) demo"),
    *_pose_fields("W", "fused T_world_flange"),
    *_wrench_fields("E"),
)

DEMO_V1 = KindSpec(
    kind="demo",
    version=1,
    doc=(
        "One demonstration on a uniform time grid: the fused flange pose in the world and the "
        "wrench at the flange, bias and tool gravity removed; idle head and tail trimmed."
    ),
    tables=(
        TableSpec(
            "demo",
            (
                *_DEMO_FIELDS,
                Field("cam1", pa.bool_(), "", "", "cam1 saw the marker within this sample"),
                Field("cam2", pa.bool_(), "", "", "cam2 saw the marker within this sample"),
                Field("pos_std_m", F64, "m", "W", "smoothed position standard deviation"),
                Field("rot_std_rad", F64, "rad", "W", "smoothed orientation standard deviation"),
            ),
            doc="Wrench columns are at the flange E, compensated (bias and gravity removed).",
        ),
        TableSpec(
            "camera_poses",
            (
                T_NS,
                Field("camera", STR, "", "", "cam1 or cam2"),
                *_pose_fields("W", "T_world_flange seen by this camera alone"),
            ),
            doc="Each camera's own flange pose estimate, before fusion (for views and checks).",
            optional=True,
        ),
    ),
)

ALIGNED_SET_V1 = KindSpec(
    kind="aligned_set",
    version=1,
    doc=(
        "The demos of one scenario warped by DTW onto the time axis of a reference demo, all "
        "of one length M. Any program may write it; cutpipe fit reads every such table."
    ),
    tables=(
        TableSpec(
            "aligned",
            (
                Field("demo", STR, "", "", "demo name, one per demonstration"),
                Field("k", I32, "", "", "sample index on the common axis, 0..M-1"),
                Field("t", F64, "s", "", "time of sample k on the reference demo's axis"),
                *_pose_fields("W", "T_world_flange"),
                *_wrench_fields("E"),
            ),
            doc="L x M rows; wrench at the flange E, compensated.",
        ),
        TableSpec(
            "paths",
            (
                Field("demo", STR, "", "", "demo name"),
                Field("i", I32, "", "", "index on the reference demo"),
                Field("j", I32, "", "", "index on this demo (before warping)"),
            ),
            doc="The DTW warping path of each demo against the reference (monotone, end to end).",
            optional=True,
        ),
    ),
)


I8 = pa.int8()

PHASES_TABLE = TableSpec(
    "phases",
    (
        Field("demo", STR, "", "", "demo name"),
        Field("phase", I8, "", "", "1 approach-penetrate, 2 cut, 3 leave (Wu & Billard)"),
        Field("k_start", I32, "", "", "first sample of the phase"),
        Field("k_end", I32, "", "", "one past the last sample of the phase"),
        Field("t_start", F64, "s", "", "time of the first sample"),
        Field("t_end", F64, "s", "", "time of the last sample"),
    ),
    doc=(
        "The three phases of each demo, from speed and contact force (docs/variable-impedance.md);"
        " absent when a demo has no contact, and in version 1 artifacts (computed on reading)."
    ),
    optional=True,
)

_DAMPING_FIELDS = tuple(
    Field(f"d{a}", F64, "N*s/m", "W", f"arm damping semi-axis along {a} of W (>= 0)") for a in "xyz"
)

RECORDING_V2 = KindSpec(
    kind="recording",
    version=2,
    doc=RECORDING_V1.doc + " Version 2 adds the optional arm_damping table.",
    tables=(
        *RECORDING_V1.tables,
        TableSpec(
            "arm_damping",
            (T_NS, *_DAMPING_FIELDS, Field("frame_id", STR, "", "", "header.frame_id, W")),
            doc="/human/arm_damping (geometry_msgs/Vector3Stamped), the arm's damping.",
            optional=True,
        ),
        TableSpec(
            "tool_pose",
            (T_NS, *_pose_fields("M", "T_mocap_body")),
            doc="The knife's rigid body in the motion-capture frame M, on the system's clock.",
            optional=True,
        ),
    ),
)

DAMPING_DEMO_TABLE = TableSpec(
    "arm_damping",
    (Field("t", F64, "s", "", "time of the demo sample"), *_DAMPING_FIELDS),
    doc="The arm damping resampled onto the demo's grid (linear interpolation); absent without "
    "the topic.",
    optional=True,
)

DAMPING_ALIGNED_TABLE = TableSpec(
    "arm_damping",
    (
        Field("demo", STR, "", "", "demo name"),
        Field("k", I32, "", "", "sample index on the common axis"),
        *_DAMPING_FIELDS,
    ),
    doc="The arm damping warped like the demo; present only when every demo has it.",
    optional=True,
)


DEMO_V2 = KindSpec(
    kind="demo",
    version=2,
    doc=DEMO_V1.doc + " Version 2 adds the phases and arm_damping tables.",
    tables=(*DEMO_V1.tables, PHASES_TABLE, DAMPING_DEMO_TABLE),
)

ALIGNED_SET_V2 = KindSpec(
    kind="aligned_set",
    version=2,
    doc=ALIGNED_SET_V1.doc
    + " Version 2 adds the phases and arm_damping tables (on the common axis).",
    tables=(*ALIGNED_SET_V1.tables, PHASES_TABLE, DAMPING_ALIGNED_TABLE),
)


def _arr(name: str, shape: tuple[int, ...], unit: str, frame: str, doc: str) -> ArraySpec:
    return ArraySpec(name, "float64", shape, unit, frame, doc)


SKILL_V1 = KindSpec(
    kind="skill",
    version=1,
    doc=(
        "A cutting skill (docs/method.md §4-5): the quaternion DMP with the logistic phase, "
        "the feed-forward wrench over the phase, the admittance parameters, the latent model "
        "(PCA + GMM) it was learned from and its quality figures. Self-contained: "
        "cutpipe/skill_runtime.py loads it with numpy and json alone."
    ),
    tables=(),
    npz=(
        NpzSpec(
            "skill",
            (
                _arr("dmp_weights_pos", (-1, 3), "m", "W", "position forcing weights w_p"),
                _arr("dmp_weights_rot", (-1, 3), "rad", "W", "orientation forcing weights w_q"),
                _arr("dmp_centers", (-1,), "", "", "basis centres c_n (phase units)"),
                _arr("dmp_widths", (-1,), "", "", "basis widths h_n (1 / phase units^2)"),
                _arr("alpha_s", (), "", "", "phase constant 2 ln(0.01/0.99)"),
                _arr("dmp_stiffness", (), "", "", "K of both transformation systems"),
                _arr("dmp_damping", (), "", "", "D of both transformation systems"),
                _arr("tau_s", (), "s", "", "duration tau of the learned reference"),
                _arr("dt_s", (), "s", "", "step of the learning grid (default rollout step)"),
                _arr("x0", (3,), "m", "W", "start position x_0"),
                _arr("x_goal", (3,), "m", "W", "goal position x_g"),
                _arr("q0_wxyz", (4,), "", "W", "start orientation q_0"),
                _arr("q_goal_wxyz", (4,), "", "W", "goal orientation q_g"),
                _arr("ref_t", (-1,), "s", "", "time of the reference samples"),
                _arr("ref_s", (-1,), "", "", "phase of the reference samples"),
                _arr("ref_x", (-1, 3), "m", "W", "GMR reference position X_ref"),
                _arr("ref_quat_wxyz", (-1, 4), "", "W", "GMR reference orientation Q_ref"),
                _arr("ref_wrench", (-1, 6), "N, N*m", "E", "feed-forward wrench F_ref"),
                _arr("admittance_M", (6,), "kg, kg*m^2", "E", "virtual inertia per axis"),
                _arr("admittance_K", (6,), "N/m, N*m/rad", "E", "stiffness per axis"),
                _arr("admittance_Gamma", (6,), "", "E", "stiffness factors per axis"),
                _arr("pca_components", (-1, 12), "", "", "PCA axes (standardised features)"),
                _arr("pca_mean", (12,), "", "", "PCA mean (standardised features)"),
                _arr("feature_mean", (12,), "m, rad, N, N*m", "", "feature means"),
                _arr("feature_scale", (12,), "m, rad, N, N*m", "", "feature scales (1: const)"),
                _arr("pca_explained_variance_ratio", (-1,), "", "", "per kept component"),
                _arr("quat_mean_wxyz", (4,), "", "W", "mean orientation of the scenario"),
                _arr("gmm_weights", (-1,), "", "", "GMM priors pi_k"),
                _arr("gmm_means", (-1, -1), "s, 1", "", "GMM means over [t, z]"),
                _arr("gmm_covariances", (-1, -1, -1), "s^2, s, 1", "", "GMM covariances"),
                *(
                    _arr(f"quality_{n}", (), u, "", d)
                    for n, u, d in (
                        ("explained_ratio", "", "explained variance ratio of the kept dims"),
                        ("pe_avg_m", "m", "PE_avg: GMR reference vs the demos"),
                        ("oe_avg_rad", "rad", "OE_avg: GMR reference vs the demos"),
                        ("pca_recon_m", "m", "PCA encode-decode position error"),
                        ("pca_recon_rad", "rad", "PCA encode-decode orientation error"),
                        ("gmr_vs_mean_m", "m", "GMR reference vs the pointwise demo mean"),
                        ("gmr_vs_mean_rad", "rad", "GMR reference vs the pointwise demo mean"),
                        ("rollout_rmse_m", "m", "DMP rollout vs the reference, RMSE"),
                        ("rollout_rmse_rad", "rad", "DMP rollout vs the reference, RMSE"),
                        ("goal_error_m", "m", "rollout end vs x_g"),
                    )
                ),
            ),
            doc="The skill; feature order x y z rx ry rz fx fy fz tx ty tz.",
        ),
    ),
)


def _vic_arrays() -> tuple[ArraySpec, ...]:
    out: list[ArraySpec] = []
    for ds, what in (("ds1", "cut"), ("ds2", "approach / return"), ("ds3", "leave")):
        out += [
            _arr(f"{ds}_priors", (-1,), "", "", f"SEDS priors of {ds.upper()} ({what})"),
            _arr(f"{ds}_means", (-1, 6), "m, m/s", "W", "SEDS means over [xi, xi_dot]"),
            _arr(f"{ds}_covariances", (-1, 6, 6), "m^2, m^2/s, m^2/s^2", "W", "SEDS covariances"),
            _arr(f"{ds}_attractor", (3,), "m", "W", f"attractor of {ds.upper()}"),
        ]
    for g, what in (("force_gmr", "position (m) -> force (N)"), ("speed_gmr", "force -> speed")):
        out += [
            _arr(f"{g}_priors", (-1,), "", "", f"GMR {what}: priors"),
            _arr(f"{g}_means", (-1, -1), "", "W", f"GMR {what}: means over [input, output]"),
            _arr(f"{g}_covariances", (-1, -1, -1), "", "W", f"GMR {what}: covariances"),
        ]
    out += [
        _arr("gpr_x_train", (-1, 3), "N", "W", "force -> damping GPR: training forces"),
        _arr("gpr_y_train", (-1, 3), "N*s/m", "W", "GPR training damping semi-axes"),
        _arr("gpr_constant", (), "", "", "GPR kernel C (normalised outputs)"),
        _arr("gpr_length_scale", (3,), "N", "", "GPR RBF length scales"),
        _arr("gpr_noise", (), "", "", "GPR white noise level (normalised outputs)"),
        _arr("gpr_y_mean", (3,), "N*s/m", "", "GPR output normalisation: mean"),
        _arr("gpr_y_std", (3,), "N*s/m", "", "GPR output normalisation: scale"),
        _arr("cut_dir", (3,), "", "W", "unit horizontal cut direction"),
        _arr("surface_normal", (3,), "", "W", "n: vertical, pointing into the tissue"),
        _arr("start", (3,), "m", "W", "mean start position of the demos"),
        _arr("contact", (3,), "m", "W", "mean position of the first contact in the demos"),
    ]
    for n, u, d in (
        ("gain_a", "", "a of eq. (14)"),
        ("v_max_m_s", "m/s", "speed limit"),
        ("damping_max_n_s_m", "N*s/m", "damping eigenvalue limit"),
        ("damping_min_n_s_m", "N*s/m", "damping eigenvalue floor"),
        ("lambda_1c_n_s_m", "N*s/m", "constant part of lambda_1 (eq. 18)"),
        ("phi_m", "m", "disturbance threshold of eq. (6)"),
        ("reach_m", "m", "a DS has arrived within this distance"),
        ("return_tol_m", "m", "the return to a disturbance ends within this distance"),
        ("follow_tau_s", "s", "time constant of the moving attractor along e2"),
        ("va_epsilon_m", "m", "epsilon of eq. (11)"),
        ("tank_max_j", "J", "s_m, the energy tank's maximum"),
        ("tank_threshold_j", "J", "theta_s of eqs. (20), (27)"),
        ("tank_s0_j", "J", "s(0), the tank's initial energy"),
    ):
        out.append(_arr(n, (), u, "", d))
    return tuple(out)


SKILL_V2 = KindSpec(
    kind="skill",
    version=2,
    doc=SKILL_V1.doc
    + " Version 2 adds vic.npz, the variable-impedance skill of Wu & Billard (three SEDS "
    "models, the IO models, gains and limits; docs/variable-impedance.md), absent when the "
    "demos could not give it.",
    tables=(),
    npz=(
        *SKILL_V1.npz,
        NpzSpec("vic", _vic_arrays(), doc="The variable-impedance skill (numpy only to load)."),
    ),
)

KINDS: dict[str, KindSpec] = {
    spec.kind: spec for spec in (RECORDING_V2, CALIBRATION_V2, DEMO_V2, ALIGNED_SET_V2, SKILL_V2)
}

#: Earlier versions still read and still published in schemas/ (an older
#: version lacks only optional parts).
OLDER_SPECS: tuple[KindSpec, ...] = (
    RECORDING_V1,
    CALIBRATION_V1,
    DEMO_V1,
    ALIGNED_SET_V1,
    SKILL_V1,
)

#: Every version still read, by kind.
READABLE_VERSIONS: dict[str, tuple[int, ...]] = {k: (v.version,) for k, v in KINDS.items()}
for _older in OLDER_SPECS:
    READABLE_VERSIONS[_older.kind] = tuple(
        sorted({*READABLE_VERSIONS[_older.kind], _older.version})
    )


def _table2_fields() -> tuple[Field, ...]:
    out = []
    for a in ("fx", "fy", "fz", "tx", "ty", "tz"):
        unit = "N" if a[0] == "f" else "N*m"
        for stat in ("max", "min", "mean"):
            out.append(Field(f"{a}_{stat}", F64, unit, "E", f"{stat} of measured {a} over the run"))
    return tuple(out)


_RUN_KEYS = (
    Field("controller", STR, "", "", "ivac or position"),
    Field("offset_m", F64, "m", "W", "plate height offset of the run"),
)

SIMULATION_V1 = KindSpec(
    kind="simulation",
    version=1,
    doc=(
        "A skill executed on a simulated 6-joint arm (docs/method.md §6, IVAC at 50 Hz, and "
        "the position baseline) cutting a simulated block on a rigid plate, one run per "
        "controller and plate offset: traces, per-run figures (the paper's Table 2 and the cut "
        "quality of Wu & Billard) and the kerf each run left."
    ),
    tables=(
        TableSpec(
            "runs",
            (
                *_RUN_KEYS,
                Field("status", STR, "", "", "ok, or stopped (protective stop on the force limit)"),
                Field("stop_reason", STR, "", "", "why the run stopped, empty when ok"),
                Field("steps", I64, "", "", "control steps recorded"),
                Field("success", pa.bool_(), "", "", "cut length 100 % and no stop"),
                Field("cut_length_pct", F64, "%", "", "expected length cut through"),
                Field("cut_depth_pct", F64, "%", "", "shallowest cut over the expected length"),
                Field("peak_contact_force_n", F64, "N", "W", "largest |contact force|"),
                Field("peak_plate_force_n", F64, "N", "W", "largest plate normal force"),
                Field("joint_limit_hits", I64, "", "", "steps with a joint rate or angle clipped"),
                Field("pos_err_max_m", F64, "m", "W", "largest |x_flange - x_d|"),
                Field("pos_err_rms_m", F64, "m", "W", "RMS |x_flange - x_d|"),
                Field("rot_err_max_rad", F64, "rad", "W", "largest orientation error to q_d"),
                Field("ik_err_max_m", F64, "m", "W", "largest |x_r - x_d| of the reference"),
                Field(
                    "chatter_per_s", F64, "1/s", "", "sign changes of the fz step per s in contact"
                ),
                Field("plate_chatter_per_s", F64, "1/s", "", "the same while on the plate"),
                Field("stability_index_max", F64, "", "", "largest discrete stability index (< 2)"),
                *_table2_fields(),
            ),
            doc="One row per controller and plate offset.",
        ),
        TableSpec(
            "traces",
            (
                *_RUN_KEYS,
                Field("k", I32, "", "", "control step"),
                Field("t", F64, "s", "", "time from the start of the skill"),
                *_pose_fields("W", "T_world_flange of the arm (theta_m)"),
                *(Field(f"{a}_d", F64, "m", "W", f"desired flange position {a}") for a in "xyz"),
                Field("pos_err_m", F64, "m", "W", "|x_flange - x_d|"),
                Field("rot_err_rad", F64, "rad", "W", "orientation error to q_d"),
                *_wrench_fields("E"),
                *(
                    Field(f"ff_{a}", F64, "N" if a[0] == "f" else "N*m", "E", f"feed-forward {a}")
                    for a in ("fx", "fy", "fz", "tx", "ty", "tz")
                ),
                *(Field(f"contact_f{a}", F64, "N", "W", f"contact force {a}") for a in "xyz"),
                Field("plate_fn", F64, "N", "W", "plate normal force on the edge tip"),
                Field("edge_in_tissue_m", F64, "m", "", "edge length inside the block"),
                Field("limit_hit", pa.bool_(), "", "", "a joint rate or angle clipped this step"),
                *(Field(f"q{i}", F64, "rad", "", f"joint {i} angle theta_m") for i in range(1, 7)),
            ),
            doc="Per control step (50 Hz); wrench columns: the measured F_fb at the flange, in E.",
        ),
        TableSpec(
            "kerf",
            (
                *_RUN_KEYS,
                Field("u_m", F64, "m", "", "bin centre along the cut, from the block's centre"),
                Field("depth_m", F64, "m", "", "cut depth from the block's top"),
            ),
            doc="The cut each run left, per kerf bin.",
        ),
    ),
)


def _v1_null(name: str, type_: pa.DataType, unit: str, frame: str, doc: str) -> Field:
    """A column added in simulation version 2: null when read from a version-1 artifact."""
    return Field(name, type_, unit, frame, doc, nullable=True)


#: Version 2 (docs/simulation.md): the edge mechanics' energy balance, the
#: press-push-slice figures and the force decomposition (paper's Fig. 7).
SIMULATION_V2 = replace(
    SIMULATION_V1,
    version=2,
    tables=(
        replace(
            SIMULATION_V1.tables[0],
            fields=(
                *SIMULATION_V1.tables[0].fields,
                _v1_null("separated", pa.bool_(), "", "", "kerf through the whole cross-section"),
                _v1_null("peak_normal_force_n", F64, "N", "W", "largest vertical contact force"),
                _v1_null(
                    "slice_force_err_pct", F64, "%", "", "press-push-slice: slice |f - f_d| / f_d"
                ),
                _v1_null("knife_work_j", F64, "J", "", "work of the knife on the environment"),
                _v1_null("fracture_energy_j", F64, "J", "", "toughness times the new surface"),
                _v1_null("friction_energy_j", F64, "J", "", "friction dissipated along the edge"),
                _v1_null("board_energy_j", F64, "J", "", "friction and damping on the board"),
                _v1_null("stored_energy_j", F64, "J", "", "elastic energy left at the end"),
                _v1_null("energy_residual_pct", F64, "%", "", "work less the parts, % of work"),
            ),
        ),
        replace(
            SIMULATION_V1.tables[1],
            fields=(
                *SIMULATION_V1.tables[1].fields,
                _v1_null("phase", I8, "", "", "press-push-slice: 1 press 2 push 3 slice 4 lift"),
                *(
                    _v1_null(f"{part}_f{a}", F64, "N", "W", f"{part} part of the contact force")
                    for part in ("fracture", "friction", "board")
                    for a in "xyz"
                ),
                _v1_null("slice_ratio", F64, "", "", "mean |slice/push ratio| of cutting elements"),
            ),
        ),
        SIMULATION_V1.tables[2],
    ),
)

#: Version 3 (docs/variable-impedance.md §7): the torque-level runs of the five
#: variable-impedance controllers and the paper's experiments, two optional tables.
SIMULATION_V3 = replace(
    SIMULATION_V2,
    version=3,
    doc=SIMULATION_V2.doc
    + " Version 3 adds vic_runs and vic_traces: the variable-impedance controllers of Wu & "
    "Billard on a torque-level loop, and their Tables I-III and Fig. 12, when asked for.",
    tables=(*SIMULATION_V2.tables, *VIC_TABLES),
)

KINDS[SIMULATION_V3.kind] = SIMULATION_V3
OLDER_SPECS = (*OLDER_SPECS, SIMULATION_V1, SIMULATION_V2)
READABLE_VERSIONS[SIMULATION_V3.kind] = (1, 2, 3)
