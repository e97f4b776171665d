#pragma once

// Angle constants and conversions: the one place for them (no local copies of pi).
namespace aurora::geometry {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

constexpr double DegToRad(double deg) { return deg * (kPi / 180.0); }
constexpr double RadToDeg(double rad) { return rad * (180.0 / kPi); }

}  // namespace aurora::geometry
