#pragma once
/// @file calibration.hpp
/// What the brain regions know about the rig's optics (SPEC §3 "Image Jacobians"): ᶜᵘJ_w (4×3,
/// px of the published frames per µm), ᶜᵅJ_w per object (2×2, rad/rad), the objects' radii and
/// lengths, and each camera's principal-point row (vision::resolve_identities needs it). Written by
/// `neuroservo calibrate`, on a real rig as on the simulated one (deploy/config/calibration.yaml is
/// such a run); evaluation::exact_calibration gives the simulator's exact values for training
/// labels and benches. YAML via yaml-cpp.
#include <Eigen/Core>
#include <array>
#include <iosfwd>
#include <string>

#include <neuroservo/control/drive.hpp>
#include <neuroservo/io/param.hpp>

namespace neuroservo::regions {

struct Calibration {
  Eigen::Matrix<double, 4, 3> J_u = Eigen::Matrix<double, 4, 3>::Zero();  ///< rank 3 [px/µm]
  /// ᶜᵅJ_w per object at a reference pose (rows α1, α2; columns yaw, pitch). It depends on the
  /// pose; PlanningTeacher by default recomputes it from J_u and the current axis instead.
  std::array<Eigen::Matrix2d, 2> J_alpha{Eigen::Matrix2d::Identity(),
                                         Eigen::Matrix2d::Identity()};
  std::array<double, 2> radius_um{492.5, 492.5};  ///< R of a, b (> 0)
  std::array<double, 2> length_um{6000.0, 6000.0};  ///< L of a, b (> 0; .inf = semi-infinite)
  std::array<double, 2> v0_px{0.0, 0.0};  ///< principal-point row per camera [px], finite
  std::string source;  ///< provenance (free text), e.g. "simulator model (exact)"

  /// Throws std::invalid_argument (io::ParamError) naming the field: each against table(), then
  /// J_u's v rows must depend on z. (J_u must be finite with rank 3: eqs. 9, 10 and 16 need its
  /// pseudo-inverse; each J_alpha finite, rank 1 allowed, see planning.hpp.)
  void validate(const std::string& owner = "Calibration") const;
  /// J_u, J_alpha_a, J_alpha_b, radius_um, length_um, v0_px declared once: validate and the
  /// calibration file's reader use them.
  static const io::Table<Calibration>& table();
  /// Px per µm of camera i (0 or 1), from the rows of J_u: |∂(u_i, v_i)/∂p| / √2 is not exact for
  /// an oblique view, so this takes |∂v_i/∂z| (both cameras look horizontally: v measures height).
  double px_per_um(int camera) const;
  /// The control library's Jacobians for object o's rotation block (J_u shared).
  control::ImageJacobians jacobians(int object) const;
};

/// Reads a calibration file through io::ConfigReader. Keys (all required except source):
///   J_u: 4 rows of 3; J_alpha_a, J_alpha_b: 2 rows of 2; radius_um: [a, b]; length_um: [a, b];
///   v0_px: [cam1, cam2]; source: text.
/// Throws io::ConfigError "<origin>: key '<key>' <what is wrong>" (unknown keys too).
Calibration parse_calibration(io::ConfigReader& cfg);
/// The same from YAML text; `origin` names the file in messages.
Calibration parse_calibration(const std::string& yaml_text, const std::string& origin = "<string>");
/// Reads a file (std::runtime_error if unreadable, else as parse_calibration).
Calibration load_calibration(const std::string& path);
/// Writes YAML; `header` lines are written first as '#' comments.
void write_calibration(std::ostream& out, const Calibration& c, const std::string& header);
void save_calibration(const std::string& path, const Calibration& c, const std::string& header);

}  // namespace neuroservo::regions
