/* alloc_count.c — see alloc_count.h. */
#define _GNU_SOURCE
#include <stddef.h>
#include <stdlib.h>

#include "alloc_count.h"

void *__libc_malloc(size_t n);
void *__libc_calloc(size_t n, size_t size);
void *__libc_realloc(void *p, size_t n);
void __libc_free(void *p);

static _Atomic int armed;
static _Atomic unsigned long allocations;

void alloc_count_arm(int on)
{
    if (on) allocations = 0;   /* stopping keeps the count for the caller to read */
    armed = on;
}

unsigned long alloc_count(void) { return allocations; }

void *malloc(size_t n)
{
    if (armed) allocations++;
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t size)
{
    if (armed) allocations++;
    return __libc_calloc(n, size);
}

void *realloc(void *p, size_t n)
{
    if (armed) allocations++;
    return __libc_realloc(p, n);
}

void free(void *p) { __libc_free(p); }

int alloc_count_works(void)
{
    alloc_count_arm(1);
    void *volatile p = malloc(32);
    alloc_count_arm(0);
    free(p);
    return alloc_count() == 1;
}
