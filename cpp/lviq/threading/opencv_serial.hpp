#pragma once
// Runs a function with every OpenCV parallel loop inside it on the calling thread.
//
// The front end's thread tracks while the estimator's thread holds the other core: OpenCV's
// own parallel loops (KLT's per-point loop, the pyramids) would hand part of each frame to a
// TBB worker that then competes with the estimator for that core, and spend CPU splitting and
// waiting. OpenCV runs a parallel_for_ nested in another one serially (core/src/parallel.cpp),
// so a one-element parallel_for_ around `fn` does that, without cv::setNumThreads, which would
// change the whole process for good. OpenCV's nesting flag is the process's, though: while `fn`
// runs, a parallel loop another thread starts in the same OpenCV library runs serially too (in
// lviq none does: the superpixels and the tracking are both on the front end's thread). The
// results are the same to the bit: each loop's items are computed alike on whichever thread
// runs them.
#include <functional>

namespace lviq {

void runOpenCvSerially(const std::function<void()>& fn);

}  // namespace lviq
