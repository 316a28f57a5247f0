/* alloc_count — counts heap allocations of the whole process, for the tests
 * of the real-time contract ("no heap in the 1 kHz path").  Linking
 * alloc_count.c replaces malloc, calloc, realloc and free (glibc's own calls
 * included: symbols in the executable take precedence) with forwarders to
 * glibc's __libc_* allocator that count while armed.  Not for ASan builds,
 * which bring their own malloc. */
#ifndef AIRBRAKE_TESTS_ALLOC_COUNT_H
#define AIRBRAKE_TESTS_ALLOC_COUNT_H

/* Zeroes the count and starts (1) or stops (0) counting. */
void alloc_count_arm(int on);
/* Allocations (malloc, calloc, realloc) counted since the last arm. */
unsigned long alloc_count(void);

/* 1 if the counter sees one malloc made while armed (the interposition
 * works in this executable), else 0: run it first, or a zero proves nothing. */
int alloc_count_works(void);

#endif
