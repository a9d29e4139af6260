/* The platform's floor for a 1 kHz deadline: a C loop under SCHED_FIFO 30 with locked
 * memory sleeps to absolute 1 ms deadlines (clock_nanosleep, CLOCK_MONOTONIC) and counts
 * the wake-ups later than 1 ms and 0.5 ms. No Python, no DDS: what the machine itself
 * allows. Built and run by bench_platform_jitter.py; argument: periods (default 20000). */
#define _GNU_SOURCE
#include <stdio.h>
#include <time.h>
#include <sched.h>
#include <sys/mman.h>
#include <stdlib.h>
int main(int argc, char**argv){
  struct sched_param sp={.sched_priority=30}; sched_setscheduler(0,SCHED_FIFO,&sp); mlockall(MCL_CURRENT|MCL_FUTURE);
  struct timespec next, now; clock_gettime(CLOCK_MONOTONIC,&next);
  long late1=0, late05=0, n=argc > 1 ? atol(argv[1]) : 20000; double maxl=0;
  for(long i=0;i<n;i++){ next.tv_nsec+=1000000; if(next.tv_nsec>=1000000000){next.tv_nsec-=1000000000;next.tv_sec++;}
    clock_nanosleep(CLOCK_MONOTONIC,TIMER_ABSTIME,&next,NULL); clock_gettime(CLOCK_MONOTONIC,&now);
    double l=(now.tv_sec-next.tv_sec)*1e3+(now.tv_nsec-next.tv_nsec)/1e6; if(l>maxl)maxl=l; if(l>1.0)late1++; if(l>0.5)late05++; }
  printf("periods %ld, wake-up later than 1 ms: %ld, than 0.5 ms: %ld, max %.3f ms\n", n, late1, late05, maxl); return 0; }
