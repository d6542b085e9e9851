surgym_test(nn_layer_test SOURCES layer_test.cc LIBS surgym_nn)
# Counts malloc calls by replacing malloc, which AddressSanitizer and ThreadSanitizer do too.
if(NOT SURGYM_SANITIZE AND NOT SURGYM_TSAN)
  surgym_test(nn_no_allocation_test SOURCES no_allocation_test.cc LIBS surgym_ppo surgym_bc_learner
              surgym_a3c)
endif()
