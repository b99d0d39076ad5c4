// Observe and ObserveStream: frame decoding, the scene's writer lock, the snapshot request.
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "service.h"
#include "service_common.h"

namespace ngf::server {

namespace {

// Bytes a keyframe of `frame` adds to a scene (depth, colour, graspness target, bookkeeping):
// an upper bound the per-scene limit is checked against before the frame is fused.
int64_t KeyframeBytes(const RgbdFrame& frame) {
  return static_cast<int64_t>(frame.depth_m.num_pixels()) * 16 + 4096;
}

}  // namespace

absl::Status NgfService::DoObserve(grpc::CallbackServerContext* ctx, const v1::ObserveRequest& req,
                                   v1::ObserveReply* rep) {
  const auto start = std::chrono::steady_clock::now();
  NGF_ASSIGN_OR_RETURN(auto entry, s_->registry->Get(req.scene_id()));
  Timer decode;
  NGF_ASSIGN_OR_RETURN(const RgbdFrame frame, DecodeObserve(req, s_->limits()));
  const double decode_ms = decode.ElapsedMs();
  std::unique_lock<std::shared_timed_mutex> lock(entry->mu, std::defer_lock);
  NGF_RETURN_IF_ERROR(LockForCall(ctx, lock, entry->id));
  const double queue_ms = MsSince(start) - decode_ms;
  if (entry->deleted)
    return absl::NotFoundError(absl::StrCat("scene_id: no scene '", entry->id, "'"));
  const int64_t bytes = entry->scene->memory().total();
  if (bytes + KeyframeBytes(frame) > s_->config.max_scene_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "observe: scene '", entry->id, "' holds ", bytes, " bytes; this frame would take it over ",
        "the limit of ", s_->config.max_scene_bytes, " per scene (--max-scene-bytes)"));
  }
  NGF_ASSIGN_OR_RETURN(const scene::SceneObserveStats st, entry->scene->Observe(frame));
  entry->memory_bytes = entry->scene->memory().total();
  *rep->mutable_scene() = RefreshInfo(*entry);
  lock.unlock();
  v1::ObserveTimings* t = rep->mutable_timings();
  t->set_graspness_ms(st.graspness_ms);
  t->set_mapping_ms(st.mapping_ms);
  t->set_mesh_ms(st.mesh_ms);
  t->set_embree_ms(st.embree_ms);
  t->set_total_ms(st.total_ms);
  t->set_decode_ms(decode_ms);
  t->set_queue_ms(queue_ms);
  if (s_->store) s_->store->Request(entry);  // written by the store's thread, after this reply
  return absl::OkStatus();
}

namespace {

// ObserveStream: collects the chunks, then runs DoObserve on a worker.
class ObserveStreamReactor : public grpc::ServerReadReactor<v1::ObserveChunk> {
 public:
  ObserveStreamReactor(NgfService* service, grpc::CallbackServerContext* ctx,
                       v1::ObserveReply* reply)
      : service_(service), ctx_(ctx), reply_(reply) {
    const ServerConfig& c = service_->state()->config;
    // Z16 or F32 depth plus RGB8 colour of the largest frame allowed, with room for headers.
    max_bytes_ = c.max_image_pixels * 7 + (1 << 20);
    if (absl::Status auth = service_->Authorize(ctx); !auth.ok()) {
      Done(auth);
      return;
    }
    StartRead(&chunk_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // the client finished writing
      if (chunks_ == 0) {
        Done(absl::InvalidArgumentError("observe_stream: no chunks"));
        return;
      }
      service_->state()->pool->Submit([this] {
        absl::Status st = CallAlive(ctx_, "before the call started");
        if (st.ok()) st = service_->DoObserve(ctx_, request_, reply_);
        Done(st);
      });
      return;
    }
    if (absl::Status st = Append(); !st.ok()) {
      Done(st);
      return;
    }
    StartRead(&chunk_);
  }

  void OnDone() override { delete this; }

 private:
  absl::Status Append() {
    const std::string where = absl::StrCat("observe_stream.chunk[", chunks_, "]");
    if (chunks_ == 0) {
      if (!chunk_.has_header()) return absl::InvalidArgumentError(where + ": no header");
      request_ = std::move(*chunk_.mutable_header());
    } else if (chunk_.has_header()) {
      return absl::InvalidArgumentError(where + ": header again (only the first chunk has one)");
    }
    ++chunks_;
    const uint64_t total = request_.depth().data().size() + request_.color().data().size() +
                           chunk_.depth_data().size() + chunk_.color_data().size();
    if (total > static_cast<uint64_t>(max_bytes_)) {
      return absl::ResourceExhaustedError(absl::StrCat(where, ": the frame passes ", max_bytes_,
                                                       " bytes, the server's limit for one frame"));
    }
    request_.mutable_depth()->mutable_data()->append(chunk_.depth_data());
    request_.mutable_color()->mutable_data()->append(chunk_.color_data());
    return absl::OkStatus();
  }

  void Done(const absl::Status& st) {
    service_->Record("ObserveStream", request_.scene_id(), start_, st);
    Finish(ToGrpc(st));
  }

  NgfService* service_;
  grpc::CallbackServerContext* ctx_;
  v1::ObserveReply* reply_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  v1::ObserveChunk chunk_;
  v1::ObserveRequest request_;
  int64_t max_bytes_ = 0;
  int chunks_ = 0;
};

}  // namespace

grpc::ServerReadReactor<v1::ObserveChunk>* NgfService::ObserveStream(
    grpc::CallbackServerContext* ctx, v1::ObserveReply* rep) {
  return new ObserveStreamReactor(this, ctx, rep);
}

}  // namespace ngf::server
