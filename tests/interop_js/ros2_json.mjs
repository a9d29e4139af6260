// Shared by read_bag.mjs and live_client.mjs: decoding CDR with a ros2msg schema the way
// Foxglove Studio does, and turning decoded messages into plain JSON.
//
// plain(): BigInt (times, int64/uint64 fields) -> number when it is a safe integer, else a
// decimal string; typed arrays -> plain arrays; non-finite floats -> "NaN", "Infinity",
// "-Infinity" (JSON has no literal for them). Time/Duration fields are {sec, nanosec} (the
// default ROS 2 timeType of MessageReader).
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

export function plain(value) {
  if (typeof value === "bigint") {
    const n = Number(value);
    return Number.isSafeInteger(n) ? n : value.toString();
  }
  if (typeof value === "number") {
    return Number.isFinite(value) ? value : String(value);
  }
  if (ArrayBuffer.isView(value) || Array.isArray(value)) {
    return Array.from(value, plain);
  }
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

// A MessageReader for a channel's CDR messages; throws unless the encodings are cdr/ros2msg.
export function cdrReader(topic, messageEncoding, schemaEncoding, schemaText) {
  if (messageEncoding !== "cdr") {
    throw new Error(`channel ${topic}: message encoding ${messageEncoding}, not cdr`);
  }
  if (schemaEncoding !== "ros2msg") {
    throw new Error(`channel ${topic}: schema ${schemaEncoding ?? "missing"}, not ros2msg`);
  }
  return new MessageReader(parse(schemaText, { ros2: true }));
}
