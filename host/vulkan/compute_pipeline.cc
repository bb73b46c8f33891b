#include "host/vulkan/compute_pipeline.h"

#include <stdexcept>
#include <utility>

#include "host/vulkan/vulkan_error.h"
#include "host/vulkan/vulkan_loader.h"

namespace obsfm::vulkan {

ComputePipeline ComputePipeline::Create(
    const Device& device, const uint32_t* spirv, size_t spirv_bytes,
    uint32_t num_buffers, uint32_t push_constant_bytes,
    const std::vector<int32_t>& specialization, uint32_t max_sets) {
  ComputePipeline p;
  p.device_ = device.handle();
  p.num_buffers_ = num_buffers;
  VkShaderModuleCreateInfo module{};
  module.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  module.codeSize = spirv_bytes;
  module.pCode = spirv;
  CheckVk(Vk().vkCreateShaderModule(p.device_, &module, nullptr, &p.module_),
          "vkCreateShaderModule");

  std::vector<VkDescriptorSetLayoutBinding> bindings(num_buffers);
  for (uint32_t i = 0; i < num_buffers; ++i) {
    bindings[i] = {};
    bindings[i].binding = i;
    bindings[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo set_layout{};
  set_layout.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  set_layout.bindingCount = num_buffers;
  set_layout.pBindings = bindings.data();
  CheckVk(Vk().vkCreateDescriptorSetLayout(p.device_, &set_layout, nullptr,
                                           &p.set_layout_),
          "vkCreateDescriptorSetLayout");

  VkPushConstantRange push{};
  push.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  push.size = push_constant_bytes;
  VkPipelineLayoutCreateInfo layout{};
  layout.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  layout.setLayoutCount = 1;
  layout.pSetLayouts = &p.set_layout_;
  layout.pushConstantRangeCount = push_constant_bytes > 0 ? 1 : 0;
  layout.pPushConstantRanges = &push;
  CheckVk(Vk().vkCreatePipelineLayout(p.device_, &layout, nullptr, &p.layout_),
          "vkCreatePipelineLayout");

  std::vector<VkSpecializationMapEntry> entries(specialization.size());
  for (size_t i = 0; i < specialization.size(); ++i) {
    entries[i].constantID = static_cast<uint32_t>(i);
    entries[i].offset = static_cast<uint32_t>(i * sizeof(int32_t));
    entries[i].size = sizeof(int32_t);
  }
  VkSpecializationInfo spec{};
  spec.mapEntryCount = static_cast<uint32_t>(entries.size());
  spec.pMapEntries = entries.data();
  spec.dataSize = specialization.size() * sizeof(int32_t);
  spec.pData = specialization.data();
  VkComputePipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = p.module_;
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = specialization.empty() ? nullptr : &spec;
  info.layout = p.layout_;
  CheckVk(Vk().vkCreateComputePipelines(p.device_, VK_NULL_HANDLE, 1, &info,
                                        nullptr, &p.pipeline_),
          "vkCreateComputePipelines");

  VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                            num_buffers * max_sets};
  VkDescriptorPoolCreateInfo pool{};
  pool.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pool.maxSets = max_sets;
  pool.poolSizeCount = 1;
  pool.pPoolSizes = &size;
  CheckVk(Vk().vkCreateDescriptorPool(p.device_, &pool, nullptr, &p.pool_),
          "vkCreateDescriptorPool");
  return p;
}

VkDescriptorSet ComputePipeline::BindBuffers(
    const std::vector<const Buffer*>& buffers) {
  if (buffers.size() != num_buffers_) {
    throw std::logic_error("ComputePipeline::BindBuffers: wrong buffer count");
  }
  VkDescriptorSetAllocateInfo alloc{};
  alloc.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  alloc.descriptorPool = pool_;
  alloc.descriptorSetCount = 1;
  alloc.pSetLayouts = &set_layout_;
  VkDescriptorSet set;
  CheckVk(Vk().vkAllocateDescriptorSets(device_, &alloc, &set),
          "vkAllocateDescriptorSets");
  std::vector<VkDescriptorBufferInfo> infos(buffers.size());
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  for (size_t i = 0; i < buffers.size(); ++i) {
    infos[i] = {buffers[i]->handle(), 0, VK_WHOLE_SIZE};
    writes[i] = {};
    writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[i].dstSet = set;
    writes[i].dstBinding = static_cast<uint32_t>(i);
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  Vk().vkUpdateDescriptorSets(device_, static_cast<uint32_t>(writes.size()),
                              writes.data(), 0, nullptr);
  return set;
}

void ComputePipeline::ResetSets() {
  CheckVk(Vk().vkResetDescriptorPool(device_, pool_, 0),
          "vkResetDescriptorPool");
}

void ComputePipeline::Destroy() {
  if (device_ == VK_NULL_HANDLE) return;
  if (pool_) Vk().vkDestroyDescriptorPool(device_, pool_, nullptr);
  if (pipeline_) Vk().vkDestroyPipeline(device_, pipeline_, nullptr);
  if (layout_) Vk().vkDestroyPipelineLayout(device_, layout_, nullptr);
  if (set_layout_)
    Vk().vkDestroyDescriptorSetLayout(device_, set_layout_, nullptr);
  if (module_) Vk().vkDestroyShaderModule(device_, module_, nullptr);
  pool_ = VK_NULL_HANDLE;
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  module_ = VK_NULL_HANDLE;
}

ComputePipeline::~ComputePipeline() { Destroy(); }

ComputePipeline::ComputePipeline(ComputePipeline&& o) noexcept
    : device_(o.device_),
      module_(std::exchange(o.module_, VK_NULL_HANDLE)),
      set_layout_(std::exchange(o.set_layout_, VK_NULL_HANDLE)),
      layout_(std::exchange(o.layout_, VK_NULL_HANDLE)),
      pipeline_(std::exchange(o.pipeline_, VK_NULL_HANDLE)),
      pool_(std::exchange(o.pool_, VK_NULL_HANDLE)),
      num_buffers_(o.num_buffers_) {}

ComputePipeline& ComputePipeline::operator=(ComputePipeline&& o) noexcept {
  if (this != &o) {
    Destroy();
    device_ = o.device_;
    module_ = std::exchange(o.module_, VK_NULL_HANDLE);
    set_layout_ = std::exchange(o.set_layout_, VK_NULL_HANDLE);
    layout_ = std::exchange(o.layout_, VK_NULL_HANDLE);
    pipeline_ = std::exchange(o.pipeline_, VK_NULL_HANDLE);
    pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
    num_buffers_ = o.num_buffers_;
  }
  return *this;
}

}  // namespace obsfm::vulkan
