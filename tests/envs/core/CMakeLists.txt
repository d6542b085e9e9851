surgym_test(envs_core_test
  SOURCES env_test.cc mujoco_model_test.cc registry_test.cc space_test.cc vector_env_test.cc
          env_checker_test.cc wrappers_test.cc
  LIBS surgym_envs_core surgym_fixture)
# Its own binary: it replaces the global operator new to count allocations.
surgym_test(envs_core_alloc_test SOURCES no_allocation_test.cc
  LIBS surgym_envs_core surgym_fixture surgym_colon surgym_panda_family)
