/* For the sanitizer run only (scripts/asan-tests): LD_PRELOADed so that dlclose() keeps every shared
 * object mapped. The Vulkan loader unloads the driver (lavapipe) and the validation layer when the
 * instance is destroyed; LeakSanitizer runs at exit and then sees their allocations with
 * "<unknown module>" stacks that no suppression can name. Keeping them loaded lets LSan attribute
 * (and ctest/lsan.supp suppress) third-party leaks by library. */
int dlclose(void* handle) {
    (void)handle;
    return 0;
}
