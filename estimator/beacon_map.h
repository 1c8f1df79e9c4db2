#pragma once
/// @file beacon_map.h
/// @brief One particle's map: beacon id -> its belief, kept sorted by id.
///
/// Copy-on-write at the level of single beacons: copying a map copies only the pointers, so after
/// resampling every child shares its parent's beliefs. set() only re-points this map's entry;
/// the belief another map points at is never touched (a shared BeaconPdf is never written), so
/// one particle's update cannot leak into another particle's map. A belief this map alone holds
/// may be written in place (writable()).
#include <algorithm>
#include <atomic>
#include <memory>
#include <utility>
#include <vector>

#include "core/ids.h"
#include "estimator/beacon_pdf.h"

namespace rolab {

class BeaconMap {
 public:
  using Entry = std::pair<BeaconId, BeaconPdf::Ptr>;

  /// The belief about `id`, or nullptr when the beacon is not in the map.
  const BeaconPdf* find(BeaconId id) const {
    const auto it = lowerBound(id);
    return it != entries_.end() && it->first == id ? it->second.get() : nullptr;
  }
  /// The shared pointer itself (to compare sharing in tests); empty when absent.
  BeaconPdf::Ptr share(BeaconId id) const {
    const auto it = lowerBound(id);
    return it != entries_.end() && it->first == id ? it->second : BeaconPdf::Ptr();
  }
  /// The belief about `id` for writing in place (BeaconPdf::updateInPlace) when this map is its
  /// only holder, else nullptr (absent, or shared with another map or a caller: then it must be
  /// replaced through set(), copy-on-write). Each particle's map is written by one thread only,
  /// and a belief only this map holds cannot be copied by anyone meanwhile, so the count is exact.
  BeaconPdf* writable(BeaconId id) {
    const auto it = lowerBound(id);
    if (it == entries_.end() || it->first != id || it->second.use_count() != 1) return nullptr;
    // The count fell to 1 when another map, maybe on another thread, dropped its pointer after its
    // last read; use_count() is a relaxed load, so this fence orders those reads before our writes.
    std::atomic_thread_fence(std::memory_order_acquire);
    // Every belief is made non-const (std::make_shared<BeaconPdf>), so writing through it is sound.
    return const_cast<BeaconPdf*>(it->second.get());
  }
  /// Inserts or replaces the belief about `id`.
  void set(BeaconId id, BeaconPdf::Ptr pdf) {
    const auto it = entries_.begin() + (lowerBound(id) - entries_.cbegin());
    if (it != entries_.end() && it->first == id) {
      it->second = std::move(pdf);
    } else {
      entries_.insert(it, {id, std::move(pdf)});
    }
  }
  const std::vector<Entry>& entries() const { return entries_; }
  /// Replaces every belief by a copy of its own, ring positions included, so that this map shares
  /// nothing with any other (what copy-on-write avoids; RbpfConfig::deep_copy_maps uses it to
  /// measure the saving).
  void deepCopy() {
    for (Entry& e : entries_) e.second = e.second->deepCopy();
  }
  std::size_t size() const { return entries_.size(); }
  void clear() { entries_.clear(); }

 private:
  std::vector<Entry>::const_iterator lowerBound(BeaconId id) const {
    return std::lower_bound(entries_.begin(), entries_.end(), id,
                            [](const Entry& e, BeaconId v) { return e.first < v; });
  }

  std::vector<Entry> entries_;
};

}  // namespace rolab
