// An output folder that a run replaces whole or not at all (issue 23).
//
// A run writes into a fresh staging folder inside its target, `<target>/.bbm-staging.<id>/`,
// and only when every file is complete moves them into the target, one rename each, the
// manifest (results.json) last. Until then the previous run's report stays whole; a run killed
// while solving or writing leaves the previous outputs as they were, and the next run into the
// folder removes the dead run's staging folder. A run killed while moving its files has marked
// its staging folder first (`.bbm-committing`), and the next run finishes the moves: the
// staged files are complete, so rolling forward is always safe.
//
// Why inside the target and file by file, not a folder swapped beside it: nothing outside the
// output folder is ever created or deleted, the folder keeps its inode (a shell sitting in it,
// a symlink to it, its permissions and ACLs), and a user's own files in it are never moved. Of
// the old outputs only the files the old manifest lists are deleted (compare/report/paths.h).
//
// Two runs into one folder never interleave: the second waits on the first's advisory lock
// (flock on the folder itself) and then writes its own whole set.
//
// Under mpirun every rank writes its FEM pieces into the staging folder, whose name all ranks
// derive from the launcher's job id; only rank 0 locks, cleans up and commits.
#pragma once

#include <functional>
#include <string>

namespace bbm::compare {

class OutputFolder {
 public:
  // `target` is created when missing (InputError naming `option` when it cannot be, or is not
  // writable). `on_wait` is told, once, when another run holds the folder's lock.
  OutputFolder(const std::string& target, const std::string& option, bool root,
               const std::function<void(const std::string&)>& on_wait = nullptr);
  ~OutputFolder();  // without commit(): the staging folder is removed, the target untouched
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::string& dir() const { return staging_; }     // where this run writes
  const std::string& target() const { return target_; }  // where its files end up
  // Move the staged files into the target (results.json last) and delete the old outputs the
  // new run did not replace. Throws OutputError naming the file and the OS reason.
  void commit();
  // Every path into the staging folder inside `text` turned into the path it will have once
  // committed (for results.json and the messages, which outlive the staging folder).
  std::string final_paths(std::string text) const;

 private:
  std::string target_, staging_;
  int lock_fd_ = -1;
  bool root_ = true, committed_ = false;
};

// What dead runs left in `target`: a staging folder whose owner's process is gone is removed,
// or, when it was marked as committing, its moves are finished. `keep` is this run's own.
void clean_dead_staging(const std::string& target, const std::string& keep);

}  // namespace bbm::compare
