#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <vector>

#include "host/vulkan/buffer.h"
#include "host/vulkan/device.h"

namespace obsfm::vulkan {

// A compute pipeline from embedded SPIR-V: `num_buffers` storage buffers
// at bindings 0..n-1, push constants, int specialization constants
// (constant_id 0, 1, ...), and a descriptor pool for its sets. Move-only.
class ComputePipeline {
 public:
  static ComputePipeline Create(const Device& device, const uint32_t* spirv,
                                size_t spirv_bytes, uint32_t num_buffers,
                                uint32_t push_constant_bytes,
                                const std::vector<int32_t>& specialization = {},
                                uint32_t max_sets = 16);
  ~ComputePipeline();
  ComputePipeline(ComputePipeline&& other) noexcept;
  ComputePipeline& operator=(ComputePipeline&& other) noexcept;
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;

  VkPipeline handle() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  // A descriptor set binding these buffers, from the pool (valid until
  // ResetSets).
  VkDescriptorSet BindBuffers(const std::vector<const Buffer*>& buffers);
  void ResetSets();

 private:
  ComputePipeline() = default;
  void Destroy();
  VkDevice device_ = VK_NULL_HANDLE;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  uint32_t num_buffers_ = 0;
};

}  // namespace obsfm::vulkan
