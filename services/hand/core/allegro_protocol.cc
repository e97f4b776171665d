#include "services/hand/core/allegro_protocol.h"

#include <algorithm>
#include <cmath>

#include "common/geometry/angles.h"

namespace aurora::hand::allegro {
namespace {

using geometry::kPi;

void PutI16(int16_t v, uint8_t* out) {
  const auto u = static_cast<uint16_t>(v);
  out[0] = static_cast<uint8_t>(u & 0xFF);
  out[1] = static_cast<uint8_t>(u >> 8);
}

int16_t GetI16(const uint8_t* in) {
  return static_cast<int16_t>(static_cast<uint16_t>(in[0] | (in[1] << 8)));
}

int16_t SaturatedI16(double v) {
  return static_cast<int16_t>(std::lround(std::clamp(v, -32768.0, 32767.0)));
}

CanFrame Frame(uint8_t command, int hand_id, uint8_t dlc) {
  CanFrame f;
  f.id = CanId(command, hand_id);
  f.dlc = dlc;
  return f;
}

}  // namespace

uint32_t CanId(uint8_t command, int hand_id) {
  return (static_cast<uint32_t>(command) << 2) | (static_cast<uint32_t>(hand_id) & 0x3);
}
uint8_t CommandOf(uint32_t can_id) { return static_cast<uint8_t>((can_id >> 2) & 0xFF); }
int HandIdOf(uint32_t can_id) { return static_cast<int>(can_id & 0x3); }

CanFrame SystemOn(int hand_id) { return Frame(kSystemOn, hand_id, 0); }
CanFrame SystemOff(int hand_id) { return Frame(kSystemOff, hand_id, 0); }

CanFrame SetPeriod(int hand_id, int period_ms) {
  CanFrame f = Frame(kSetPeriod, hand_id, 3);
  f.data[0] = static_cast<uint8_t>(std::clamp(period_ms, 0, 255));
  return f;
}

CanFrame SetTorque(int hand_id, int finger, const std::array<double, 4>& pwm, double max_pwm) {
  CanFrame f = Frame(static_cast<uint8_t>(kSetTorque + finger), hand_id, 8);
  for (int k = 0; k < 4; ++k) {
    PutI16(SaturatedI16(std::clamp(pwm[k], -max_pwm, max_pwm)), &f.data[2 * k]);
  }
  return f;
}

std::optional<FingerPose> DecodeFingerPose(const CanFrame& frame, int hand_id) {
  if (frame.rtr || frame.dlc != 8 || frame.id > 0x7FF || HandIdOf(frame.id) != hand_id) {
    return std::nullopt;
  }
  const uint8_t command = CommandOf(frame.id);
  if (command < kFingerPose || command >= kFingerPose + kFingers) return std::nullopt;
  FingerPose p;
  p.finger = command - kFingerPose;
  for (int k = 0; k < 4; ++k) {
    p.joint_rad[k] = GetI16(&frame.data[2 * k]) * kPoseDegPerRaw * kPi / 180.0;
  }
  return p;
}

CanFrame EncodeFingerPose(int hand_id, const FingerPose& pose) {
  CanFrame f = Frame(static_cast<uint8_t>(kFingerPose + pose.finger), hand_id, 8);
  for (int k = 0; k < 4; ++k) {
    PutI16(SaturatedI16(pose.joint_rad[k] * 180.0 / kPi / kPoseDegPerRaw), &f.data[2 * k]);
  }
  return f;
}

const char* FingerName(int finger) {
  static const char* kNames[kFingers] = {"index", "middle", "ring", "thumb"};
  return finger >= 0 && finger < kFingers ? kNames[finger] : "?";
}

}  // namespace aurora::hand::allegro
