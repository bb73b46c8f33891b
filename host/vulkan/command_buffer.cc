#include "host/vulkan/command_buffer.h"

#include <utility>

#include "host/vulkan/vulkan_error.h"
#include "host/vulkan/vulkan_loader.h"

namespace obsfm::vulkan {

CommandBuffer CommandBuffer::Create(const Device& device, uint32_t max_stamps) {
  CommandBuffer c;
  c.device_ = &device;
  c.capacity_ = 2 + max_stamps;
  VkCommandBufferAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  alloc.commandPool = device.command_pool();
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  CheckVk(Vk().vkAllocateCommandBuffers(device.handle(), &alloc, &c.buffer_),
          "vkAllocateCommandBuffers");
  VkFenceCreateInfo fence{};
  fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  CheckVk(Vk().vkCreateFence(device.handle(), &fence, nullptr, &c.fence_),
          "vkCreateFence");
  if (device.info().timestamp_period_ns > 0) {
    VkQueryPoolCreateInfo q{};
    q.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    q.queryType = VK_QUERY_TYPE_TIMESTAMP;
    q.queryCount = c.capacity_;
    CheckVk(Vk().vkCreateQueryPool(device.handle(), &q, nullptr, &c.queries_),
            "vkCreateQueryPool");
  }
  return c;
}

void CommandBuffer::Begin() {
  CheckVk(Vk().vkResetCommandBuffer(buffer_, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  CheckVk(Vk().vkBeginCommandBuffer(buffer_, &begin), "vkBeginCommandBuffer");
  used_ = 0;
  if (queries_) {
    Vk().vkCmdResetQueryPool(buffer_, queries_, 0, capacity_);
    Vk().vkCmdWriteTimestamp(buffer_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
                             queries_, used_++);
  }
}

bool CommandBuffer::Stamp() {
  if (!queries_ || used_ + 1 >= capacity_) return false;
  Vk().vkCmdWriteTimestamp(buffer_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT,
                           queries_, used_++);
  return true;
}

void CommandBuffer::Copy(const Buffer& src, const Buffer& dst,
                         VkDeviceSize bytes) {
  const VkBufferCopy region{0, 0, bytes};
  Vk().vkCmdCopyBuffer(buffer_, src.handle(), dst.handle(), 1, &region);
}

void CommandBuffer::Dispatch(const ComputePipeline& pipeline,
                             VkDescriptorSet set, const void* push_constants,
                             uint32_t push_bytes, uint32_t groups_x,
                             uint32_t groups_y) {
  Vk().vkCmdBindPipeline(buffer_, VK_PIPELINE_BIND_POINT_COMPUTE,
                         pipeline.handle());
  Vk().vkCmdBindDescriptorSets(buffer_, VK_PIPELINE_BIND_POINT_COMPUTE,
                               pipeline.layout(), 0, 1, &set, 0, nullptr);
  if (push_bytes > 0) {
    Vk().vkCmdPushConstants(buffer_, pipeline.layout(),
                            VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes,
                            push_constants);
  }
  Vk().vkCmdDispatch(buffer_, groups_x, groups_y, 1);
}

void CommandBuffer::Barrier() {
  VkMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  barrier.srcAccessMask =
      VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT |
                          VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT;
  Vk().vkCmdPipelineBarrier(
      buffer_,
      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT |
          VK_PIPELINE_STAGE_HOST_BIT,
      0, 1, &barrier, 0, nullptr, 0, nullptr);
}

double CommandBuffer::SubmitAndWait() {
  if (queries_) {
    Vk().vkCmdWriteTimestamp(buffer_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT,
                             queries_, used_++);
  }
  CheckVk(Vk().vkEndCommandBuffer(buffer_), "vkEndCommandBuffer");
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &buffer_;
  const VkDevice device = device_->handle();
  CheckVk(Vk().vkResetFences(device, 1, &fence_), "vkResetFences");
  CheckVk(Vk().vkQueueSubmit(device_->queue(), 1, &submit, fence_),
          "vkQueueSubmit");
  CheckVk(Vk().vkWaitForFences(device, 1, &fence_, VK_TRUE, UINT64_MAX),
          "vkWaitForFences");
  stamp_seconds_.clear();
  if (!queries_) return 0.0;
  std::vector<uint64_t> stamps(used_);
  CheckVk(Vk().vkGetQueryPoolResults(
              device, queries_, 0, used_, stamps.size() * sizeof(uint64_t),
              stamps.data(), sizeof(uint64_t),
              VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
  const double period = 1e-9 * device_->info().timestamp_period_ns;
  for (uint32_t i = 1; i + 1 < used_; ++i) {
    stamp_seconds_.push_back((stamps[i] - stamps[0]) * period);
  }
  return (stamps[used_ - 1] - stamps[0]) * period;
}

void CommandBuffer::Destroy() {
  if (!device_) return;
  const VkDevice device = device_->handle();
  if (queries_) Vk().vkDestroyQueryPool(device, queries_, nullptr);
  if (fence_) Vk().vkDestroyFence(device, fence_, nullptr);
  if (buffer_)
    Vk().vkFreeCommandBuffers(device, device_->command_pool(), 1, &buffer_);
  queries_ = VK_NULL_HANDLE;
  fence_ = VK_NULL_HANDLE;
  buffer_ = VK_NULL_HANDLE;
}

CommandBuffer::~CommandBuffer() { Destroy(); }

CommandBuffer::CommandBuffer(CommandBuffer&& o) noexcept
    : device_(std::exchange(o.device_, nullptr)),
      buffer_(std::exchange(o.buffer_, VK_NULL_HANDLE)),
      fence_(std::exchange(o.fence_, VK_NULL_HANDLE)),
      queries_(std::exchange(o.queries_, VK_NULL_HANDLE)),
      capacity_(o.capacity_),
      used_(o.used_) {}

CommandBuffer& CommandBuffer::operator=(CommandBuffer&& o) noexcept {
  if (this != &o) {
    Destroy();
    device_ = std::exchange(o.device_, nullptr);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    fence_ = std::exchange(o.fence_, VK_NULL_HANDLE);
    queries_ = std::exchange(o.queries_, VK_NULL_HANDLE);
    capacity_ = o.capacity_;
    used_ = o.used_;
  }
  return *this;
}

}  // namespace obsfm::vulkan
