#pragma once
// What every lrod process needs to speak gRPC the same way: absl <-> gRPC status conversion
// (their codes are the same numbers), the message size limits, and channels with them set.

#include <cstdint>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"

namespace lrod::wire {

// Largest message any lrod channel or server sends or accepts (a kept frame is about 1 MiB, a
// task's partial models a few MiB). Set explicitly on both sides; larger is RESOURCE_EXHAUSTED.
inline constexpr int kMaxMessageBytes = 64 << 20;

grpc::Status ToGrpc(const absl::Status& status);
absl::Status FromGrpc(const grpc::Status& status);

// Channel arguments with the message limits (and keepalive so a vanished peer is noticed).
grpc::ChannelArguments DefaultChannelArguments();

// An insecure channel to `address` ("host:port") with DefaultChannelArguments.
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address);

// Applies the message limits to a server under construction.
void ConfigureServerBuilder(grpc::ServerBuilder& builder);

}  // namespace lrod::wire
