// A bounded single-producer / single-consumer ring of sample blocks between a decoding thread
// and the analysis: fixed memory, no allocation after construction, errors carried across.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <span>
#include <vector>

namespace keypose::beat::detail {

class BlockPipe {
 public:
  BlockPipe(std::size_t blocks, std::size_t block_frames)
      : storage_(blocks * block_frames), sizes_(blocks, 0), block_frames_(block_frames) {}

  /// Producer: the next free block to fill, waiting for one; empty when the pipe is closed.
  std::span<float> begin_write() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return closed_ || count_ < sizes_.size(); });
    if (closed_) return {};
    return {storage_.data() + write_ * block_frames_, block_frames_};
  }
  /// Producer: the block holds `frames` samples; 0 marks the end of the stream.
  void end_write(std::size_t frames) {
    {
      const std::lock_guard lock(mutex_);
      if (frames == 0) {
        finished_ = true;
      } else {
        sizes_[write_] = frames;
        write_ = (write_ + 1) % sizes_.size();
        ++count_;
      }
    }
    changed_.notify_all();
  }
  /// Producer: an error; the consumer stops and rethrow() throws it.
  void fail(std::exception_ptr error) {
    {
      const std::lock_guard lock(mutex_);
      error_ = std::move(error);
      finished_ = true;
    }
    changed_.notify_all();
  }

  /// Consumer: the next filled block, waiting for one; empty at the end or on an error.
  std::span<const float> begin_read() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return count_ > 0 || finished_; });
    if (error_ || count_ == 0) return {};
    return {storage_.data() + read_ * block_frames_, sizes_[read_]};
  }
  /// Consumer: done with the block begin_read() gave.
  void end_read() {
    {
      const std::lock_guard lock(mutex_);
      read_ = (read_ + 1) % sizes_.size();
      --count_;
    }
    changed_.notify_all();
  }
  /// Consumer: stop; the producer's next begin_write() returns empty.
  void close() {
    {
      const std::lock_guard lock(mutex_);
      closed_ = true;
    }
    changed_.notify_all();
  }
  /// After the producer has finished: throws its error, if any.
  void rethrow() {
    const std::lock_guard lock(mutex_);
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::vector<float> storage_;
  std::vector<std::size_t> sizes_;
  std::size_t block_frames_;
  std::size_t read_ = 0, write_ = 0, count_ = 0;
  bool finished_ = false, closed_ = false;
  std::exception_ptr error_;
  std::mutex mutex_;
  std::condition_variable changed_;
};

}  // namespace keypose::beat::detail
